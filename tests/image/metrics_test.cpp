// SSIM checked against the reference implementation (scikit-image, Debian's python3-skimage)
// on the same pixels, and PSNR and the foreground mask on cases with known answers.
#include "common/image/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "tests/run_command.h"

namespace zc::image {
namespace {

namespace fs = std::filesystem;
using test::RunCommand;

// A frame with smooth shading, edges and noise on black, and a degraded copy of it.
void Fixture(int w, int h, std::vector<float>* a, std::vector<float>* b) {
  std::mt19937 rng(9);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  a->assign(static_cast<size_t>(w) * h * 3, 0.0f);
  b->assign(a->size(), 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double dx = x - w * 0.5, dy = y - h * 0.45;
      if (dx * dx / (w * w * 0.12) + dy * dy / (h * h * 0.1) > 1) continue;  // background
      for (int c = 0; c < 3; ++c) {
        const float v = static_cast<float>(0.4 + 0.3 * std::sin(x * 0.21 + c) * std::cos(y * 0.17) +
                                           (((x / 7 + y / 5) & 1) ? 0.1 : 0.0));
        const size_t at = (static_cast<size_t>(y) * w + x) * 3 + c;
        (*a)[at] = std::clamp(v, 0.01f, 1.0f);
        (*b)[at] = std::clamp(v + noise(rng) + ((x % 4 == 3) ? 0.03f : 0.0f), 0.0f, 1.0f);
      }
    }
}

TEST(Metrics, SsimMatchesScikitImage) {
  const auto python = RunCommand("/usr/bin/python3 -c 'import skimage.metrics, numpy'");
  if (python.status != 0)
    GTEST_SKIP() << "python3-skimage is not installed (deploy/setup.sh installs it): "
                 << python.out;
  const int w = 97, h = 83;
  std::vector<float> a, b;
  Fixture(w, h, &a, &b);
  const auto la = Luma(a, w, h, 3), lb = Luma(b, w, h, 3);
  const auto mask = ForegroundMask(a, w, h, 3);
  const fs::path dir = fs::temp_directory_path() / ("zc_ssim_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const void* p, size_t bytes) {
    std::ofstream f(dir / name, std::ios::binary);
    f.write(static_cast<const char*>(p), static_cast<std::streamsize>(bytes));
  };
  write("a", la.data(), la.size() * 8);
  write("b", lb.data(), lb.size() * 8);
  write("m", mask.data(), mask.size());
  const std::string script =
      "import numpy as np, sys\n"
      "from skimage.metrics import structural_similarity as s\n"
      "d = sys.argv[1]; w, h = " +
      std::to_string(w) + ", " + std::to_string(h) +
      "\n"
      "a = np.fromfile(d + '/a').reshape(h, w); b = np.fromfile(d + '/b').reshape(h, w)\n"
      "m = np.fromfile(d + '/m', dtype=np.uint8).reshape(h, w) > 0\n"
      "_, S = s(a, b, gaussian_weights=True, sigma=1.5, use_sample_covariance=False, "
      "data_range=1.0, full=True)\n"
      "print('%.12f %.12f' % (S[m].mean(), S.mean()))\n";
  write("ssim.py", script.data(), script.size());
  const auto r = RunCommand("/usr/bin/python3 " + (dir / "ssim.py").string() + " " + dir.string());
  fs::remove_all(dir);
  ASSERT_EQ(r.status, 0) << r.out;
  double fg = 0, all = 0;
  ASSERT_EQ(std::sscanf(r.out.c_str(), "%lf %lf", &fg, &all), 2) << r.out;
  const double ours_fg = ForegroundSsim(a, b, w, h, 3, mask);
  const double ours_all = ForegroundSsim(a, b, w, h, 3, {});
  EXPECT_NEAR(ours_fg, fg, 1e-9);
  EXPECT_NEAR(ours_all, all, 1e-9);
  EXPECT_LT(fg, 0.99);  // the fixture is degraded enough to measure
  EXPECT_GT(fg, 0.3);
}

TEST(Metrics, IdenticalFramesAndKnownErrors) {
  const int w = 32, h = 24;
  std::vector<float> a, b;
  Fixture(w, h, &a, &b);
  EXPECT_DOUBLE_EQ(ForegroundSsim(a, a, w, h, 3, ForegroundMask(a, w, h, 3)), 1.0);
  EXPECT_TRUE(std::isinf(ImagePsnr(a, a)));
  std::vector<float> c = a;
  for (float& x : c) x = std::clamp(x + 0.1f, 0.0f, 1.0f);
  std::vector<float> zeros(a.size(), 0.0f), tenths(a.size(), 0.1f);
  EXPECT_NEAR(ImagePsnr(zeros, tenths), 20.0, 1e-5);
  // The mask: pixels that are not the background; with RGBA, where alpha > 0.
  const auto mask = ForegroundMask(a, w, h, 3);
  size_t on = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    on += mask[i];
    EXPECT_EQ(mask[i] != 0, a[3 * i] > 0 || a[3 * i + 1] > 0 || a[3 * i + 2] > 0);
  }
  EXPECT_GT(on, mask.size() / 4);
  EXPECT_LT(on, mask.size());
  const std::vector<float> rgba = {0, 0, 0, 0, 0.5f, 0, 0, 0.2f};
  EXPECT_EQ(ForegroundMask(rgba, 2, 1, 4), (std::vector<uint8_t>{0, 1}));
}

}  // namespace
}  // namespace zc::image
