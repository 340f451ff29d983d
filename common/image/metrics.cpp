#include "common/image/metrics.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace zc::image {
namespace {

constexpr int kRadius = 5;  // int(3.5 σ + 0.5) for σ = 1.5: an 11-tap window

std::array<double, 2 * kRadius + 1> GaussianTaps() {
  std::array<double, 2 * kRadius + 1> w{};
  double sum = 0;
  for (int i = -kRadius; i <= kRadius; ++i) sum += w[i + kRadius] = std::exp(-0.5 * i * i / 2.25);
  for (double& x : w) x /= sum;
  return w;
}

// Index i reflected into [0, n) as d c b a | a b c d | d c b a (scipy's "reflect").
int Reflect(int i, int n) {
  if (n == 1) return 0;
  const int period = 2 * n;
  i %= period;
  if (i < 0) i += period;
  return i < n ? i : period - 1 - i;
}

// Separable Gaussian filter of a width × height image.
std::vector<double> Blur(const std::vector<double>& in, int width, int height) {
  static const auto taps = GaussianTaps();
  std::vector<double> rows(in.size()), out(in.size());
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double s = 0;
      for (int k = -kRadius; k <= kRadius; ++k)
        s += taps[k + kRadius] * in[static_cast<size_t>(y) * width + Reflect(x + k, width)];
      rows[static_cast<size_t>(y) * width + x] = s;
    }
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      double s = 0;
      for (int k = -kRadius; k <= kRadius; ++k)
        s += taps[k + kRadius] * rows[static_cast<size_t>(Reflect(y + k, height)) * width + x];
      out[static_cast<size_t>(y) * width + x] = s;
    }
  return out;
}

}  // namespace

double ImagePsnr(std::span<const float> a, std::span<const float> b) {
  double sq = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = std::clamp(a[i], 0.0f, 1.0f) - std::clamp(b[i], 0.0f, 1.0f);
    sq += d * d;
  }
  const double mse = sq / static_cast<double>(a.size());
  return mse > 0 ? 10.0 * std::log10(1.0 / mse) : INFINITY;
}

std::vector<double> Luma(std::span<const float> img, int width, int height, int channels) {
  std::vector<double> y(static_cast<size_t>(width) * height);
  for (size_t i = 0; i < y.size(); ++i) {
    const float* p = &img[i * channels];
    y[i] = 0.299 * std::clamp(p[0], 0.f, 1.f) + 0.587 * std::clamp(p[1], 0.f, 1.f) +
           0.114 * std::clamp(p[2], 0.f, 1.f);
  }
  return y;
}

std::vector<double> SsimMap(const std::vector<double>& a, const std::vector<double>& b, int width,
                            int height) {
  const size_t n = a.size();
  std::vector<double> aa(n), bb(n), ab(n);
  for (size_t i = 0; i < n; ++i) {
    aa[i] = a[i] * a[i];
    bb[i] = b[i] * b[i];
    ab[i] = a[i] * b[i];
  }
  const auto ma = Blur(a, width, height), mb = Blur(b, width, height);
  const auto maa = Blur(aa, width, height), mbb = Blur(bb, width, height),
             mab = Blur(ab, width, height);
  constexpr double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  std::vector<double> s(n);
  for (size_t i = 0; i < n; ++i) {
    const double va = maa[i] - ma[i] * ma[i], vb = mbb[i] - mb[i] * mb[i],
                 cov = mab[i] - ma[i] * mb[i];
    s[i] = ((2 * ma[i] * mb[i] + c1) * (2 * cov + c2)) /
           ((ma[i] * ma[i] + mb[i] * mb[i] + c1) * (va + vb + c2));
  }
  return s;
}

std::vector<uint8_t> ForegroundMask(std::span<const float> ref, int width, int height, int channels,
                                    const float* background) {
  std::vector<uint8_t> mask(static_cast<size_t>(width) * height);
  for (size_t i = 0; i < mask.size(); ++i) {
    const float* p = &ref[i * channels];
    if (channels == 4) {
      mask[i] = p[3] > 0;
      continue;
    }
    for (int c = 0; c < 3; ++c) mask[i] |= p[c] != (background ? background[c] : 0.0f);
  }
  return mask;
}

double ForegroundSsim(std::span<const float> a, std::span<const float> b, int width, int height,
                      int channels, const std::vector<uint8_t>& mask) {
  const auto s =
      SsimMap(Luma(a, width, height, channels), Luma(b, width, height, channels), width, height);
  double sum = 0;
  size_t count = 0;
  for (size_t i = 0; i < s.size(); ++i)
    if (mask.empty() || mask[i]) {
      sum += s[i];
      ++count;
    }
  return count ? sum / static_cast<double>(count) : 1.0;
}

}  // namespace zc::image
