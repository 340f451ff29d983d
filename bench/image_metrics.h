// Image error metrics for benchmarks: PSNR and SSIM of float RGB(A) frames in [0, 1].
#pragma once

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

namespace zc::bench {

// PSNR over all colour channels, values clamped to [0, 1], peak 1. Infinite when identical.
inline double ImagePsnr(std::span<const float> a, std::span<const float> b) {
  double sq = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = std::clamp(a[i], 0.0f, 1.0f) - std::clamp(b[i], 0.0f, 1.0f);
    sq += d * d;
  }
  const double mse = sq / static_cast<double>(a.size());
  return mse > 0 ? 10.0 * std::log10(1.0 / mse) : INFINITY;
}

// Mean SSIM of the luma (Rec. 601) over 8×8 windows with stride 4, C1 = 0.01², C2 = 0.03².
inline double ImageSsim(std::span<const float> a, std::span<const float> b, int w, int h,
                        int channels) {
  auto luma = [&](std::span<const float> img) {
    std::vector<double> y(static_cast<size_t>(w) * h);
    for (int i = 0; i < w * h; ++i) {
      const float* p = &img[static_cast<size_t>(i) * channels];
      y[i] = 0.299 * std::clamp(p[0], 0.f, 1.f) + 0.587 * std::clamp(p[1], 0.f, 1.f) +
             0.114 * std::clamp(p[2], 0.f, 1.f);
    }
    return y;
  };
  const auto ya = luma(a), yb = luma(b);
  const double c1 = 1e-4, c2 = 9e-4;
  double total = 0;
  int windows = 0;
  const int win = std::min({8, w, h});
  for (int y0 = 0; y0 + win <= h; y0 += std::max(1, win / 2))
    for (int x0 = 0; x0 + win <= w; x0 += std::max(1, win / 2)) {
      double ma = 0, mb = 0;
      for (int y = y0; y < y0 + win; ++y)
        for (int x = x0; x < x0 + win; ++x) {
          ma += ya[y * w + x];
          mb += yb[y * w + x];
        }
      const double n = win * win;
      ma /= n;
      mb /= n;
      double va = 0, vb = 0, cov = 0;
      for (int y = y0; y < y0 + win; ++y)
        for (int x = x0; x < x0 + win; ++x) {
          const double da = ya[y * w + x] - ma, db = yb[y * w + x] - mb;
          va += da * da;
          vb += db * db;
          cov += da * db;
        }
      va /= n - 1;
      vb /= n - 1;
      cov /= n - 1;
      total += ((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
      ++windows;
    }
  return windows ? total / windows : 1.0;
}

}  // namespace zc::bench
