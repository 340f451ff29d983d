#include "common/codec/lifting.h"

#include <algorithm>
#include <cmath>
#include <cstring>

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
  // neighbours 0, 2 and 1, 3.
  float x[4][4][4];  // [z][y][vx]
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y) {
      const float* e = g + 4 * y + 16 * z;
      Split(e[0], e[1], e[2], &x[z][y][0], &x[z][y][1]);
      Split(e[1], e[2], e[3], &x[z][y][2], &x[z][y][3]);
    }
  float y[4][4][4];  // [z][vy][vx]
  for (int z = 0; z < 4; ++z)
    for (int vx = 0; vx < 4; ++vx) {
      Split(x[z][0][vx], x[z][1][vx], x[z][2][vx], &y[z][0][vx], &y[z][1][vx]);
      Split(x[z][1][vx], x[z][2][vx], x[z][3][vx], &y[z][2][vx], &y[z][3][vx]);
    }
  for (int vy = 0; vy < 4; ++vy)
    for (int vx = 0; vx < 4; ++vx) {
      const int at = vx + 4 * vy;
      Split(y[0][vy][vx], y[1][vy][vx], y[2][vy][vx], &voxels[at], &voxels[at + 16]);
      Split(y[1][vy][vx], y[2][vy][vx], y[3][vy][vx], &voxels[at + 32], &voxels[at + 48]);
    }
}

void PredictField(const float* l, float* field) {
  // Lattice index l (0..5) splits into field indices 2(l − 1), 2(l − 1) + 1 (l = 1..4). Inner
  // lattice rows are 1..4, inner field planes 2..5. Each pass computes what a later one or the
  // deblocking reads: the cell, and beyond each face the two planes at the cell's own rows.
  auto inner_l = [](int i) { return i >= 1 && i <= 4; };
  auto inner_f = [](int i) { return i >= 2 && i <= 5; };
  float x[6][6][8];  // [lz][ly][fx]
  for (int lz = 0; lz < 6; ++lz)
    for (int ly = 0; ly < 6; ++ly) {
      const bool both = inner_l(ly) && inner_l(lz);
      if (!both && !inner_l(ly) && !inner_l(lz)) continue;
      const float* e = l + 6 * ly + 36 * lz;
      for (int g = both ? 1 : 2; g <= (both ? 4 : 3); ++g)
        Split(e[g - 1], e[g], e[g + 1], &x[lz][ly][2 * g - 2], &x[lz][ly][2 * g - 1]);
    }
  float y[6][8][8];  // [lz][fy][fx]
  for (int lz = 0; lz < 6; ++lz)
    for (int fx = 0; fx < 8; ++fx) {
      if (!inner_l(lz) && !inner_f(fx)) continue;
      const bool all = inner_l(lz) && inner_f(fx);
      for (int g = all ? 1 : 2; g <= (all ? 4 : 3); ++g)
        Split(x[lz][g - 1][fx], x[lz][g][fx], x[lz][g + 1][fx], &y[lz][2 * g - 2][fx],
              &y[lz][2 * g - 1][fx]);
    }
  for (int fy = 0; fy < 8; ++fy)
    for (int fx = 0; fx < 8; ++fx) {
      if (!inner_f(fx) && !inner_f(fy)) continue;
      const bool all = inner_f(fx) && inner_f(fy);
      for (int g = all ? 1 : 2; g <= (all ? 4 : 3); ++g)
        Split(y[g - 1][fy][fx], y[g][fy][fx], y[g + 1][fy][fx],
              &field[fx + 8 * fy + 64 * (2 * g - 2)], &field[fx + 8 * fy + 64 * (2 * g - 1)]);
    }
}

void ReconstructCell(const float* field, const int32_t* sums, const Deblocking& f, int32_t lo,
                     int32_t hi, int32_t* out) {
  // The cell's decoded values before rounding, then the faces' corrections.
  float v[64], delta[64] = {};
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) {
        const int at = x + 4 * y + 16 * z;
        const float p = field[(x + 2) + 8 * (y + 2) + 64 * (z + 2)];
        v[at] = sums ? p + static_cast<float>(sums[at]) * 0.125f : p;
      }
  if (f.weight > 0) {
    // Along axis a, voxel position i (0..3) of the cell at (u, w) on the other two axes.
    constexpr int kCellStride[3] = {1, 4, 16}, kFieldStride[3] = {1, 8, 64};
    for (int a = 0; a < 3; ++a) {
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      for (int u = 0; u < 4; ++u)
        for (int w = 0; w < 4; ++w) {
          const int cell_base = u * kCellStride[b] + w * kCellStride[c];
          const int field_base = (u + 2) * kFieldStride[b] + (w + 2) * kFieldStride[c];
          for (int side = 0; side < 2; ++side) {
            // Own boundary voxel and the one inside it; the neighbour's first and second.
            const int i0 = side ? 3 : 0, i1 = side ? 2 : 1, n0 = side ? 6 : 1, n1 = side ? 7 : 0;
            const float p0 = v[cell_base + i0 * kCellStride[a]];
            const float p1 = v[cell_base + i1 * kCellStride[a]];
            const float q0 = field[field_base + n0 * kFieldStride[a]];
            const float q1 = field[field_base + n1 * kFieldStride[a]];
            if (!(std::abs(p0 - q0) < f.alpha && std::abs(p1 - p0) < f.beta &&
                  std::abs(q1 - q0) < f.beta))
              continue;
            const float d = (3.0f * (q0 - p0) - (q1 - p1)) * 0.125f;
            delta[cell_base + i0 * kCellStride[a]] += f.weight * std::clamp(d, -f.clip, f.clip);
          }
        }
    }
  }
  for (int at = 0; at < 64; ++at) {
    const float x = std::clamp(v[at] + delta[at] + 0.5f, -2.0e9f, 2.0e9f);
    out[at] = std::clamp(static_cast<int32_t>(std::floor(x)), lo, hi);
  }
}

void DecodedGroups(const float* averages, const int32_t* level2_sums, float* groups) {
  PredictGroups(averages, groups);
  if (!level2_sums) return;
  for (int g = 0; g < 8; ++g)
    groups[g] = groups[g] + static_cast<float>(level2_sums[g]) * 0.015625f;
}

}  // namespace zc::codec
