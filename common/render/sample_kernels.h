// The ray caster's per-sample arithmetic, each step in two forms: a plain scalar one, which is
// the definition, and an SSE2 one that performs the very same IEEE operations in the same order
// on several lanes at once (docs/design.md §3: vectorized paths must give the scalar bits). The ray
// caster uses the SSE2 form where the compiler targets it; tests/render/sample_kernels_test.cpp
// checks that both give identical bits.
//
//   SplitAxis     voxel coordinate → clamped base voxel and fraction (one axis);
//   Split3        the same for x, y, z of sample k: q = q0 + k·dq;
//   Trilinear     trilinear interpolation in a 5×5×5 brick (Strided: of several values);
//   LerpRgba      the baked table's interpolation between two entries.
#pragma once

#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#define ZC_RENDER_SSE2 1
#else
#define ZC_RENDER_SSE2 0
#endif

namespace zc::render::kernels {

constexpr int kBrickEdge = 5;  // a 4³ cell plus the +1 apron a trilinear sample reads

// q clamped to [0, top] (q < 0 → 0, else q > top → top), its integer part and fraction.
inline void SplitAxis(double q, double top, int64_t* base, float* frac) {
  q = q < 0.0 ? 0.0 : (q > top ? top : q);
  const int64_t i = static_cast<int64_t>(q);
  *base = i;
  *frac = static_cast<float>(q - static_cast<double>(i));
}

// Voxel coordinates of sample k: q[a] = q0[a] + k·dq[a], split per axis.
inline void Split3Scalar(const double* q0, const double* dq, const double* top, int64_t k,
                         int64_t* base, float* frac) {
  const double kd = static_cast<double>(k);
  for (int a = 0; a < 3; ++a) SplitAxis(q0[a] + kd * dq[a], top[a], &base[a], &frac[a]);
}

// c00 = p0 + (p1 − p0)·fx for the four x-edges, then along y, then along z, in a brick of
// kStride floats per voxel (p points at the channel interpolated).
template <int kStride>
inline float TrilinearStrided(const float* p, const float* f) {
  constexpr int sx = kStride, sy = kBrickEdge * kStride, sz = kBrickEdge * kBrickEdge * kStride;
  const float c00 = p[0] + (p[sx] - p[0]) * f[0];
  const float c10 = p[sy] + (p[sy + sx] - p[sy]) * f[0];
  const float c01 = p[sz] + (p[sz + sx] - p[sz]) * f[0];
  const float c11 = p[sz + sy] + (p[sz + sy + sx] - p[sz + sy]) * f[0];
  const float c0 = c00 + (c10 - c00) * f[1];
  const float c1 = c01 + (c11 - c01) * f[1];
  return c0 + (c1 - c0) * f[2];
}
inline float TrilinearScalar(const float* p, const float* f) {
  return TrilinearStrided<1>(p, f);
}

// out[c] = lo[c] + (hi[c] − lo[c])·f for c = 0..3.
inline void LerpRgbaScalar(const float* lo, const float* hi, float f, float* out) {
  for (int c = 0; c < 4; ++c) out[c] = lo[c] + (hi[c] - lo[c]) * f;
}

#if ZC_RENDER_SSE2
// Needs every top[a] < 2^31 (the base voxels are converted as 32-bit integers).
// maxpd(0, q) returns q unless 0 > q, minpd(top, q) returns q unless top < q: the scalar
// conditionals exactly, signed zeros included.
inline void Split3Sse2(const double* q0, const double* dq, const double* top, int64_t k,
                       int64_t* base, float* frac) {
  const double kd = static_cast<double>(k);
  const __m128d kd2 = _mm_set1_pd(kd);
  __m128d qxy = _mm_add_pd(_mm_loadu_pd(q0), _mm_mul_pd(kd2, _mm_loadu_pd(dq)));
  __m128d qz = _mm_add_sd(_mm_load_sd(q0 + 2), _mm_mul_sd(kd2, _mm_load_sd(dq + 2)));
  const __m128d zero = _mm_setzero_pd();
  qxy = _mm_min_pd(_mm_loadu_pd(top), _mm_max_pd(zero, qxy));
  qz = _mm_min_sd(_mm_load_sd(top + 2), _mm_max_sd(zero, qz));
  const __m128i ixy = _mm_cvttpd_epi32(qxy);
  const __m128i iz = _mm_cvttpd_epi32(qz);
  const __m128d fxy = _mm_sub_pd(qxy, _mm_cvtepi32_pd(ixy));
  const __m128d fz = _mm_sub_sd(qz, _mm_cvtepi32_pd(iz));
  const __m128 f = _mm_movelh_ps(_mm_cvtpd_ps(fxy), _mm_cvtpd_ps(fz));
  alignas(16) float fs[4];
  _mm_store_ps(fs, f);
  base[0] = _mm_cvtsi128_si32(ixy);
  base[1] = _mm_cvtsi128_si32(_mm_srli_si128(ixy, 4));
  base[2] = _mm_cvtsi128_si32(iz);
  frac[0] = fs[0];
  frac[1] = fs[1];
  frac[2] = fs[2];
}

// Lanes (x-edge y0z0, y1z0, y0z1, y1z1): one lerp along x, then (y0, y1) pairs, then z.
inline float TrilinearSse2(const float* p, const float* f) {
  constexpr int sy = kBrickEdge, sz = kBrickEdge * kBrickEdge;
  const __m128 v1 = _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(p)),
                                 reinterpret_cast<const __m64*>(p + sy));
  const __m128 v2 =
      _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(p + sz)),
                   reinterpret_cast<const __m64*>(p + sz + sy));
  const __m128 a = _mm_shuffle_ps(v1, v2, _MM_SHUFFLE(2, 0, 2, 0));  // p0  psy  psz  pszy
  const __m128 b = _mm_shuffle_ps(v1, v2, _MM_SHUFFLE(3, 1, 3, 1));  // the same +1 in x
  const __m128 c = _mm_add_ps(a, _mm_mul_ps(_mm_sub_ps(b, a), _mm_set1_ps(f[0])));
  const __m128 lo = _mm_shuffle_ps(c, c, _MM_SHUFFLE(2, 0, 2, 0));  // c00 c01
  const __m128 hi = _mm_shuffle_ps(c, c, _MM_SHUFFLE(3, 1, 3, 1));  // c10 c11
  const __m128 d = _mm_add_ps(lo, _mm_mul_ps(_mm_sub_ps(hi, lo), _mm_set1_ps(f[1])));
  const __m128 d1 = _mm_shuffle_ps(d, d, _MM_SHUFFLE(1, 1, 1, 1));
  const __m128 e = _mm_add_ss(d, _mm_mul_ss(_mm_sub_ss(d1, d), _mm_set_ss(f[2])));
  return _mm_cvtss_f32(e);
}

inline __m128 LerpRgbaSse2(const float* lo, const float* hi, float f) {
  const __m128 l = _mm_loadu_ps(lo);
  return _mm_add_ps(l, _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(hi), l), _mm_set1_ps(f)));
}
#endif

}  // namespace zc::render::kernels
