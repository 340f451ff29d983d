// The ray caster's per-sample arithmetic in plain scalar form: the definition that the packet
// kernel (packet_kernel.cpp) performs lane by lane, the same IEEE operations in the same order
// on every vector width (docs/design.md §3: vectorized paths must give the scalar bits).
//
//   SplitAxis   voxel coordinate → clamped base voxel and fraction (one axis);
//   Split3      the same for x, y, z of sample k: q = q0 + k·dq;
//   Trilinear   trilinear interpolation in a 5×5×5 brick (of one of several values per voxel);
//   TableRgba   the baked table's entry and its interpolation at a value;
//   Shade       two-sided Blinn–Phong with a headlight.
#pragma once

#include <cfloat>
#include <cmath>
#include <cstdint>

#include "common/render/transfer_function.h"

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
inline void Split3(const double* q0, const double* dq, const double* top, int64_t k, int64_t* base,
                   float* frac) {
  const double kd = static_cast<double>(k);
  for (int a = 0; a < 3; ++a) SplitAxis(q0[a] + kd * dq[a], top[a], &base[a], &frac[a]);
}

// c00 = p0 + (p1 − p0)·fx for the four x-edges, then along y, then along z, in a brick of
// kStride floats per voxel (p points at the value interpolated).
template <int kStride>
inline float Trilinear(const float* p, const float* f) {
  constexpr int sx = kStride, sy = kBrickEdge * kStride, sz = kBrickEdge * kBrickEdge * kStride;
  const float c00 = p[0] + (p[sx] - p[0]) * f[0];
  const float c10 = p[sy] + (p[sy + sx] - p[sy]) * f[0];
  const float c01 = p[sz] + (p[sz + sx] - p[sz]) * f[0];
  const float c11 = p[sz + sy] + (p[sz + sy + sx] - p[sz + sy]) * f[0];
  const float c0 = c00 + (c10 - c00) * f[1];
  const float c1 = c01 + (c11 - c01) * f[1];
  return c0 + (c1 - c0) * f[2];
}

// The table's colour and α at `value` (BakedTransferFunction::Lookup's bits, from the
// interpolation records): out[c] = lo[c] + d[c]·f.
inline void TableRgba(const BakedTransferFunction::View& table, float value, float* out) {
  const float p = table.Position(value);
  int i = static_cast<int>(p);
  if (i > table.entries - 1) i = table.entries - 1;
  const float f = p - static_cast<float>(i);
  const RgbaStep& s = table.steps[i];
  out[0] = s.lo.r + s.d.r * f;
  out[1] = s.lo.g + s.d.g * f;
  out[2] = s.lo.b + s.d.b * f;
  out[3] = s.lo.a + s.d.a * f;
}

// Shading coefficients in the arithmetic's own types.
struct ShadingTerms {
  float ambient = 0.3f, diffuse = 0.7f, specular = 0.2f;
  float shininess = 20.0f;
  // Integer exponents (0..1024, the default 20) take exact repeated multiplication, so every
  // machine computes the same bits; others std::pow.
  bool integer_power = true;
  unsigned power = 20;
  explicit ShadingTerms(const ShadingParams& s)
      : ambient(static_cast<float>(s.ambient)),
        diffuse(static_cast<float>(s.diffuse)),
        specular(static_cast<float>(s.specular)),
        shininess(static_cast<float>(s.shininess)),
        integer_power(s.shininess == std::floor(s.shininess) && s.shininess >= 0 &&
                      s.shininess <= 1024),
        power(integer_power ? static_cast<unsigned>(s.shininess) : 0) {}
};

// x^p: for an integer p, result ← result·base for each set bit of p (lowest first), base
// squared after each bit.
inline float Power(float x, const ShadingTerms& s) {
  if (!s.integer_power) return std::pow(x, s.shininess);
  float result = 1.0f, base = x;
  for (unsigned e = s.power; e; e >>= 1) {
    if (e & 1) result *= base;
    base *= base;
  }
  return result;
}

// std::clamp(v, 0, 1): v < 0 → 0, else 1 < v → 1, else v.
inline float Clamp01(float v) {
  return v < 0.0f ? 0.0f : (1.0f < v ? 1.0f : v);
}

// The voxel-coordinate gradient g (interpolated central differences) as a world vector:
// row i of m times g, summed left to right.
inline void GradientToWorld(const float* m, const float* g, float* world) {
  for (int i = 0; i < 3; ++i)
    world[i] = m[3 * i] * g[0] + m[3 * i + 1] * g[1] + m[3 * i + 2] * g[2];
}

// Two-sided Blinn–Phong with a headlight (docs/design.md §3): light and eye along −ω, so h = −ω and
// n·h = n·l. With len = |g|: rgb ← clamp(rgb·(ka + kd·|g·ω / len|) + ks·|g·ω / len|^p); a zero
// or non-finite gradient leaves the colour unshaded.
inline void Shade(const float* g, const float* dir, const ShadingTerms& s, float* rgb) {
  const float len = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  if (!(len > 0.0f) || !(len <= FLT_MAX)) return;
  const float ndotl = std::abs((g[0] * dir[0] + g[1] * dir[1] + g[2] * dir[2]) / len);
  const float diffuse = s.ambient + s.diffuse * ndotl;
  const float spec = s.specular * Power(ndotl, s);
  for (int c = 0; c < 3; ++c) rgb[c] = Clamp01(rgb[c] * diffuse + spec);
}

}  // namespace zc::render::kernels
