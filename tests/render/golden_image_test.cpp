// Frames of procedural volumes against golden images in tests/render/golden (binary PPM, 8-bit):
// every channel within 1/255 of the golden value (the frames are bit-identical on every
// instruction set of one build; the tolerance leaves room for another compiler's libm).
// ZC_WRITE_GOLDEN=1 rewrites the images instead (after a deliberate change of the image
// formation; look at them before committing).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/render/render_test_util.h"
#include "tests/support/test_volumes.h"

namespace zc::render {
namespace {

using volume::VoxelType;

// A head-like phantom in u16: a shell (skin), a denser blob inside (brain) and a ring (bone),
// analytic, so the frames do not depend on a random generator's implementation.
volume::Volume Phantom(int channels) {
  const std::array<int64_t, 3> n{48, 40, 44};
  auto v = zc::test::MakeVolume(
      n, channels == 1 ? VoxelType::kU16 : VoxelType::kU8,
      [&](int64_t i, int64_t j, int64_t k, int c) {
        const double x = (double(i) + 0.5) / double(n[0]) - 0.5,
                     y = (double(j) + 0.5) / double(n[1]) - 0.5,
                     z = (double(k) + 0.5) / double(n[2]) - 0.5;
        const double r = std::sqrt(x * x + y * y + z * z);
        double value = 0;
        if (r < 0.42) value = 1200;                                   // skin
        if (r < 0.36) value = 900 + 600 * std::exp(-(r * r) / 0.02);  // tissue
        const double ring = std::hypot(std::hypot(x, y) - 0.25, z);
        if (ring < 0.06) value = 3000;  // bone
        if (channels == 1 || value == 0) return value;
        const double rgb[3] = {value / 3000 * 255, (1 - r) * 200, r * 300};
        return std::min(255.0, rgb[c]);
      },
      channels);
  v.spacing = {1, 1.2, 0.9};
  return v;
}

struct GoldenCase {
  const char* name;
  bool compressed, rgb, shade;
  CameraParams camera;
};

Frame RenderCase(const GoldenCase& g) {
  const auto v = Phantom(g.rgb ? 3 : 1);
  const auto file = test::Compress(v, 0.07);
  const CompressedSource compressed(file->volume());
  const DenseSource dense(v);
  const VolumeSource& src = g.compressed ? static_cast<const VolumeSource&>(compressed)
                                         : static_cast<const VolumeSource&>(dense);
  auto tf =
      g.rgb ? TransferFunction(
                  {{0, 1, 1, 1, 0}, {60, 1, 1, 1, 0}, {90, 1, 1, 1, 0.3}, {255, 1, 1, 1, 0.6}}, {})
            : TransferFunction({{0, 0, 0, 0, 0},
                                {1000, 0.9, 0.7, 0.6, 0},
                                {1200, 0.9, 0.7, 0.6, 0.08},
                                {1400, 0.8, 0.4, 0.3, 0.02},
                                {2500, 1, 1, 0.9, 0.1},
                                {3000, 1, 1, 1, 0.9}},
                               {});
  tf.set_shading({g.shade, 0.3, 0.7, 0.2, 20});
  auto req = test::Request(96, 80, tf);
  req.camera = g.camera;
  return test::Render(src, req, 16, 2);
}

std::vector<uint8_t> ToBytes(const Frame& f) {
  std::vector<uint8_t> bytes;
  for (size_t i = 0; i < f.pixels.size(); ++i)
    bytes.push_back(
        static_cast<uint8_t>(std::lround(std::clamp(f.pixels[i], 0.0f, 1.0f) * 255.0f)));
  return bytes;
}

std::string GoldenPath(const std::string& name) {
  return std::string(ZC_RENDER_GOLDEN_DIR) + "/" + name + ".ppm";
}

TEST(GoldenImage, FramesMatchTheirGoldenImages) {
  const GoldenCase cases[] = {
      {"shaded_perspective_compressed", true, false, true, {150, 20, 1.2, 40}},
      {"shaded_orthographic_uncompressed", false, false, true, {340, -15, 1, 0}},
      {"unshaded_orthographic_compressed", true, false, false, {60, 35, 1.1, 0}},
      {"rgb_shaded_perspective", false, true, true, {240, 10, 1.3, 35}},
  };
  const bool write = std::getenv("ZC_WRITE_GOLDEN") != nullptr;
  for (const auto& g : cases) {
    SCOPED_TRACE(g.name);
    const Frame f = RenderCase(g);
    ASSERT_EQ(f.channels, 3);
    const std::vector<uint8_t> bytes = ToBytes(f);
    if (write) {
      std::ofstream out(GoldenPath(g.name), std::ios::binary);
      out << "P6\n" << f.width << " " << f.height << "\n255\n";
      out.write(reinterpret_cast<const char*>(bytes.data()),
                static_cast<std::streamsize>(bytes.size()));
      ASSERT_TRUE(out.good()) << GoldenPath(g.name);
      std::printf("[   NOTE   ] wrote %s\n", GoldenPath(g.name).c_str());
      continue;
    }
    std::ifstream in(GoldenPath(g.name), std::ios::binary);
    ASSERT_TRUE(in) << "no golden image " << GoldenPath(g.name);
    std::string magic;
    int w = 0, h = 0, max = 0;
    in >> magic >> w >> h >> max;
    in.get();
    ASSERT_EQ(magic, "P6");
    ASSERT_EQ(w, f.width);
    ASSERT_EQ(h, f.height);
    ASSERT_EQ(max, 255);
    std::vector<uint8_t> golden(bytes.size());
    in.read(reinterpret_cast<char*>(golden.data()), static_cast<std::streamsize>(golden.size()));
    ASSERT_TRUE(in.good());
    int worst = 0, off = 0, lit = 0;
    for (size_t i = 0; i < bytes.size(); ++i) {
      const int d = std::abs(int(bytes[i]) - int(golden[i]));
      worst = std::max(worst, d);
      off += d > 0;
      lit += golden[i] > 10;
    }
    EXPECT_LE(worst, 1) << off << " channel values differ";
    EXPECT_GT(lit, static_cast<int>(bytes.size() / 10)) << "a golden image with nothing in it";
  }
}

}  // namespace
}  // namespace zc::render
