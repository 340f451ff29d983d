#include "common/render/sample_kernels.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

namespace zc::render::kernels {
namespace {

#if ZC_RENDER_SSE2
bool SameBits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// The SSE2 forms must give the scalar definitions' bits (docs/design.md §3), for coordinates below
// 0, above the top, on it, at ±0 and in between.
TEST(SampleKernels, Split3Sse2GivesTheScalarBits) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-40, 300);
  const double specials[] = {0.0, -0.0, 1e-300, -1e-300, 63.0, 62.999999999999, 200.5};
  int checked = 0;
  for (int r = 0; r < 200000; ++r) {
    double q0[3], dq[3], top[3] = {63, 199, 1};
    for (int a = 0; a < 3; ++a) {
      q0[a] = r < 7 ? specials[r] : u(rng);
      dq[a] = (rng() % 4 == 0) ? 0.0 : u(rng) / 97.0;
    }
    const int64_t k = static_cast<int64_t>(rng() % 5000);
    int64_t b1[3], b2[3];
    float f1[3], f2[3];
    Split3Scalar(q0, dq, top, k, b1, f1);
    Split3Sse2(q0, dq, top, k, b2, f2);
    for (int a = 0; a < 3; ++a) {
      ASSERT_EQ(b1[a], b2[a]) << "round " << r << " axis " << a;
      ASSERT_TRUE(SameBits(f1[a], f2[a])) << "round " << r << " axis " << a;
      ASSERT_GE(b1[a], 0);
      ASSERT_LE(b1[a], static_cast<int64_t>(top[a]));
    }
    ++checked;
  }
  EXPECT_EQ(checked, 200000);
}

TEST(SampleKernels, TrilinearAndTableLerpGiveTheScalarBits) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> value(-3000, 70000), frac(0, 1);
  float brick[kBrickEdge * kBrickEdge * kBrickEdge];
  for (int r = 0; r < 20000; ++r) {
    for (float& x : brick) x = value(rng);
    const int lx = rng() % 4, ly = rng() % 4, lz = rng() % 4;
    const float* p = brick + lx + kBrickEdge * (ly + kBrickEdge * lz);
    float f[3] = {frac(rng), frac(rng), frac(rng)};
    if (r % 5 == 0) f[r % 3] = 0.0f;
    ASSERT_TRUE(SameBits(TrilinearScalar(p, f), TrilinearSse2(p, f))) << "round " << r;
    float lo[4], hi[4], out[4];
    for (int c = 0; c < 4; ++c) {
      lo[c] = frac(rng);
      hi[c] = frac(rng);
    }
    const float t = frac(rng);
    LerpRgbaScalar(lo, hi, t, out);
    alignas(16) float sse[4];
    _mm_store_ps(sse, LerpRgbaSse2(lo, hi, t));
    for (int c = 0; c < 4; ++c) ASSERT_TRUE(SameBits(out[c], sse[c])) << "round " << r;
  }
}
#else
TEST(SampleKernels, ScalarOnlyBuild) {
  GTEST_SKIP() << "no SSE2 on this target: the scalar forms are the only ones";
}
#endif

}  // namespace
}  // namespace zc::render::kernels
