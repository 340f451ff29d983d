#include "common/codec/lifting.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "common/codec/avx2_clones.h"

namespace zc::codec {
namespace {

// One axis of the predict step: value a with neighbours p, n → the halves a ∓ (n − p)/8.
// (Multiplying by 0.125f is exact: the same bits as dividing by 8.)
inline void Split(float p, float a, float n, float* lo, float* hi) {
  const float s = (n - p) * 0.125f;
  *lo = a - s;
  *hi = a + s;
}

}  // namespace

void PredictGroups(const float* a, float* groups) {
  // x: 9 rows of 3 cells → 9 rows of 2 half-cells; y: 3 planes × 2 → 2 × 2; z: 2 × 2 → 2.
  float x[3][3][2];  // [z][y][gx]
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 3; ++y) {
      const float* row = a + 3 * y + 9 * z;
      Split(row[0], row[1], row[2], &x[z][y][0], &x[z][y][1]);
    }
  float y[3][2][2];  // [z][gy][gx]
  for (int z = 0; z < 3; ++z)
    for (int gx = 0; gx < 2; ++gx)
      Split(x[z][0][gx], x[z][1][gx], x[z][2][gx], &y[z][0][gx], &y[z][1][gx]);
  for (int gy = 0; gy < 2; ++gy)
    for (int gx = 0; gx < 2; ++gx)
      Split(y[0][gy][gx], y[1][gy][gx], y[2][gy][gx], &groups[gx + 2 * gy],
            &groups[gx + 2 * gy + 4]);
}

void PredictVoxels(const float* g, float* voxels) {
  // Per axis, groups 0..3 of the lattice → voxels 0..3: groups 1 and 2 split with their
  // neighbours 0, 2 and 1, 3. Axes in the order z, y, x (PredictField's, which vectorizes).
  float z[4][4][4];  // [vz][y][x]
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      const float* e = g + x + 4 * y;
      Split(e[0], e[16], e[32], &z[0][y][x], &z[1][y][x]);
      Split(e[16], e[32], e[48], &z[2][y][x], &z[3][y][x]);
    }
  float y[4][4][4];  // [vz][vy][x]
  for (int vz = 0; vz < 4; ++vz)
    for (int x = 0; x < 4; ++x) {
      Split(z[vz][0][x], z[vz][1][x], z[vz][2][x], &y[vz][0][x], &y[vz][1][x]);
      Split(z[vz][1][x], z[vz][2][x], z[vz][3][x], &y[vz][2][x], &y[vz][3][x]);
    }
  for (int vz = 0; vz < 4; ++vz)
    for (int vy = 0; vy < 4; ++vy) {
      const float* e = y[vz][vy];
      float* out = voxels + 4 * vy + 16 * vz;
      Split(e[0], e[1], e[2], &out[0], &out[1]);
      Split(e[1], e[2], e[3], &out[2], &out[3]);
    }
}

namespace {

typedef float F8 __attribute__((vector_size(32)));
typedef float F4 __attribute__((vector_size(16)));
typedef float F2 __attribute__((vector_size(8)));
typedef int32_t I8 __attribute__((vector_size(32)));
typedef int32_t I4 __attribute__((vector_size(16)));

// Split on 8 lanes at once: the scalar operations, lane by lane.
inline void Split8(F8 p, F8 a, F8 n, F8* lo, F8* hi) {
  const F8 s = (n - p) * 0.125f;
  *lo = a - s;
  *hi = a + s;
}

// Split along the lanes of one row: lanes 0..5 (groups) → lanes 0..7 (voxels), lanes 2g − 2 and
// 2g − 1 the halves of lane g (g = 1..4). a + (−1)·s is a − s exactly, lane by lane.
inline F8 SplitLanes(F8 v) {
  const I8 at = {1, 1, 2, 2, 3, 3, 4, 4}, before = {0, 0, 1, 1, 2, 2, 3, 3},
           after = {2, 2, 3, 3, 4, 4, 5, 5};
  const F8 sign = {-1, 1, -1, 1, -1, 1, -1, 1};
  const F8 s = (__builtin_shuffle(v, after) - __builtin_shuffle(v, before)) * 0.125f;
  return __builtin_shuffle(v, at) + sign * s;
}

inline F8 Abs8(F8 x) {
  return x < 0 ? -x : x;
}

// The deblocking's correction for boundary voxels p0 (with p1 inside them) against the
// neighbour's q0, q1, lane by lane (lifting.h Deblocking).
inline F8 Correction(F8 p0, F8 p1, F8 q0, F8 q1, const Deblocking& f) {
  const F8 d = (3.0f * (q0 - p0) - (q1 - p1)) * 0.125f;
  const F8 lo = -f.clip + F8{}, hi = f.clip + F8{};
  const F8 clamped = d < lo ? lo : (d > hi ? hi : d);
  const auto ok = (Abs8(p0 - q0) < f.alpha) & (Abs8(p1 - p0) < f.beta) & (Abs8(q1 - q0) < f.beta);
  return ok ? f.weight * clamped : F8{};
}

}  // namespace

Neighbourhood::Neighbourhood(const int64_t* c, const int64_t* grid) {
  if (c[0] > 0 && c[1] > 0 && c[2] > 0 && c[0] + 1 < grid[0] && c[1] + 1 < grid[1] &&
      c[2] + 1 < grid[2]) {
    // Away from the grid's faces (most cells): no index clamps, every neighbour read.
    for (int a = 0; a < 3; ++a)
      for (int l = 0; l < 6; ++l) {
        offset[a][l] = l / 2 - 1;
        bit[a][l] = l & 1;
      }
    needed = (1u << 27) - 1;
    standard = true;
    return;
  }
  for (int a = 0; a < 3; ++a)
    for (int l = 0; l < 6; ++l) {
      int64_t g = 2 * c[a] - 2 + l;
      g = g < 0 ? 0 : (g > 2 * grid[a] - 1 ? 2 * grid[a] - 1 : g);
      offset[a][l] = static_cast<int>((g >> 1) - c[a]);
      bit[a][l] = static_cast<int>(g & 1);
    }
  int used[3] = {};  // per axis: bit o + 1 for each offset o a lattice index comes from
  for (int a = 0; a < 3; ++a)
    for (int l = 0; l < 6; ++l) used[a] |= 1 << (offset[a][l] + 1);
  for (int oz = 0, i = 0; oz < 3; ++oz)
    for (int oy = 0; oy < 3; ++oy)
      for (int ox = 0; ox < 3; ++ox, ++i)
        if ((used[0] >> ox & 1) && (used[1] >> oy & 1) && (used[2] >> oz & 1)) needed |= 1u << i;
  standard = true;
  for (int a = 0; a < 3; ++a)
    for (int l = 0; l < 6; ++l) standard &= offset[a][l] == l / 2 - 1 && bit[a][l] == (l & 1);
}

namespace {

// The 8×8 transpose of rows r[0..7] into columns c[0..7] (c[j] lane i = r[i] lane j).
inline void Transpose8(const F8* r, F8* c) {
  const I8 lo = {0, 8, 1, 9, 4, 12, 5, 13}, hi = {2, 10, 3, 11, 6, 14, 7, 15};
  const I8 lo2 = {0, 1, 8, 9, 4, 5, 12, 13}, hi2 = {2, 3, 10, 11, 6, 7, 14, 15};
  const I8 lo4 = {0, 1, 2, 3, 8, 9, 10, 11}, hi4 = {4, 5, 6, 7, 12, 13, 14, 15};
  F8 a[8], b[8];
  for (int i = 0; i < 4; ++i) {
    a[2 * i] = __builtin_shuffle(r[2 * i], r[2 * i + 1], lo);
    a[2 * i + 1] = __builtin_shuffle(r[2 * i], r[2 * i + 1], hi);
  }
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      b[4 * i + 2 * j] = __builtin_shuffle(a[4 * i + j], a[4 * i + 2 + j], lo2);
      b[4 * i + 2 * j + 1] = __builtin_shuffle(a[4 * i + j], a[4 * i + 2 + j], hi2);
    }
  for (int j = 0; j < 4; ++j) {
    c[j] = __builtin_shuffle(b[j], b[4 + j], lo4);
    c[4 + j] = __builtin_shuffle(b[j], b[4 + j], hi4);
  }
}

}  // namespace

ZC_AVX2_CLONES void ReconstructPredicted(const Neighbourhood& around, int channel,
                                         const int32_t* sums, const Deblocking& f, int32_t lo,
                                         int32_t hi, int32_t* out) {
  // The 6×6×6 lattice in rows along x, 8 lanes (lx 0..5): rows[lz][ly].
  const auto& o = around.offset;
  const auto& b = around.bit;
  F8 rows[6][6];
  if (around.standard) {
    // Away from the grid's faces: lattice index l is offset l / 2 − 1, bit l & 1, so every
    // row's cells and groups are known here (unrolled: no per-row table reads). Three pairs
    // (group bits 0, 1 of the cells at x offsets −1, 0, 1), in registers.
#pragma GCC unroll 36
    for (int at = 0; at < 36; ++at) {
      const int lz = at / 6, ly = at % 6;
      const int n = 3 * (ly / 2) + 9 * (lz / 2);
      const int g = 8 * channel + 2 * (ly & 1) + 4 * (lz & 1);
      F2 p0, p1, p2;
      std::memcpy(&p0, around.groups[n] + g, sizeof p0);
      std::memcpy(&p1, around.groups[n + 1] + g, sizeof p1);
      std::memcpy(&p2, around.groups[n + 2] + g, sizeof p2);
      const F4 a = __builtin_shufflevector(p0, p1, 0, 1, 2, 3);
      const F4 c = __builtin_shufflevector(p2, F2{}, 0, 1, 2, 3);
      rows[lz][ly] = __builtin_shufflevector(a, c, 0, 1, 2, 3, 4, 5, 6, 7);
    }
  } else {
    for (int lz = 0; lz < 6; ++lz)
      for (int ly = 0; ly < 6; ++ly) {
        const int n = 3 * (o[1][ly] + 1) + 9 * (o[2][lz] + 1);
        const int g = 8 * channel + 2 * b[1][ly] + 4 * b[2][lz];
        F8 r = {};
        for (int lx = 0; lx < 6; ++lx) r[lx] = around.groups[n + o[0][lx] + 1][g + b[0][lx]];
        rows[lz][ly] = r;
      }
  }
  // z, then y (rows of 8 lanes), then x (within the lanes): the field at voxels −2..5 (index
  // 0..7; the cell's own at 2..5), where it is read: rows with fz or fy in 2..5.
  F8 zs[8][6];  // [fz][ly]
  for (int ly = 0; ly < 6; ++ly)
    for (int g = 1; g <= 4; ++g)
      Split8(rows[g - 1][ly], rows[g][ly], rows[g + 1][ly], &zs[2 * g - 2][ly], &zs[2 * g - 1][ly]);
  F8 r[8][8];  // [fz][fy], lanes fx
  for (int fz = 0; fz < 8; ++fz) {
    F8 ys[8];
    for (int g = 1; g <= 4; ++g)
      Split8(zs[fz][g - 1], zs[fz][g], zs[fz][g + 1], &ys[2 * g - 2], &ys[2 * g - 1]);
    const bool inner_z = fz >= 2 && fz <= 5;
    for (int fy = inner_z ? 0 : 2; fy < (inner_z ? 8 : 6); ++fy) r[fz][fy] = SplitLanes(ys[fy]);
  }
  // The cell's own rows take their residual (lanes 2..5).
  if (sums)
    for (int z = 0; z < 4; ++z)
      for (int y = 0; y < 4; ++y) {
        I4 s4;
        std::memcpy(&s4, sums + 4 * y + 16 * z, sizeof s4);
        const I8 s = __builtin_shufflevector(s4, I4{}, 4, 4, 0, 1, 2, 3, 4, 4);
        r[z + 2][y + 2] = r[z + 2][y + 2] + __builtin_convertvector(s, F8) * 0.125f;
      }
  F8 delta[4][4];  // [z][y], lanes as the rows'
#pragma GCC unroll 16
  for (int i = 0; i < 16; ++i) delta[i / 4][i % 4] = F8{};  // unrolled: not a `rep stos`
  if (f.weight > 0) {
    // x faces: the own rows as columns (lane = row), lane 2 against 1, 0 and lane 5 against 6, 7.
    for (int half = 0; half < 2; ++half) {
      F8 in[8], col[8];
      for (int i = 0; i < 8; ++i) in[i] = r[2 + 2 * half + i / 4][2 + i % 4];
      Transpose8(in, col);
      const F8 minus = Correction(col[2], col[3], col[1], col[0], f);
      const F8 plus = Correction(col[5], col[4], col[6], col[7], f);
      for (int i = 0; i < 8; ++i) {
        F8& d = delta[2 * half + i / 4][i % 4];
        d[2] += minus[i];
        d[5] += plus[i];
      }
    }
    // y and z faces: whole rows against the rows beyond the face.
    const F8 own = {0, 0, 1, 1, 1, 1, 0, 0};
    for (int z = 0; z < 4; ++z) {
      const F8* p = r[z + 2];
      delta[z][0] += own * Correction(p[2], p[3], p[1], p[0], f);
      delta[z][3] += own * Correction(p[5], p[4], p[6], p[7], f);
    }
    for (int y = 0; y < 4; ++y) {
      const int fy = y + 2;
      delta[0][y] += own * Correction(r[2][fy], r[3][fy], r[1][fy], r[0][fy], f);
      delta[3][y] += own * Correction(r[5][fy], r[4][fy], r[6][fy], r[7][fy], f);
    }
  }
  const I8 vlo = lo + I8{}, vhi = hi + I8{};
  const F8 fmin = -2.0e9f + F8{}, fmax = 2.0e9f + F8{};
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y) {
      // round(x) = floor(x + ½), x clamped far inside int32 first (a damaged file).
      F8 x = r[z + 2][y + 2] + delta[z][y] + 0.5f;
      x = x < fmin ? fmin : (x > fmax ? fmax : x);
      I8 q = __builtin_convertvector(x, I8);
      q = q - (__builtin_convertvector(q, F8) > x ? 1 : 0);
      q = q < vlo ? vlo : (q > vhi ? vhi : q);
      const I4 own = __builtin_shufflevector(q, q, 2, 3, 4, 5);
      std::memcpy(out + 4 * y + 16 * z, &own, sizeof own);
    }
}

void DecodedGroups(const float* averages, const int32_t* level2_sums, float* groups) {
  PredictGroups(averages, groups);
  if (!level2_sums) return;
  for (int g = 0; g < 8; ++g)
    groups[g] = groups[g] + static_cast<float>(level2_sums[g]) * 0.015625f;
}

}  // namespace zc::codec
