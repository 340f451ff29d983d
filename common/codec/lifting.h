// The smooth prediction of lossy zero-bit encoding: a two-level lifting "predict" step over the
// Haar structure (docs/codec.md, "Prediction").
//
// Plain Haar reconstruction makes every 2³ group and 4³ cell whose details were dropped a flat
// plateau, and shading turns the plateaus' steps into a lattice of lines. Here the decoder first
// predicts a smooth field from coarser data, and the coded details are the residual of the
// original against that prediction:
//   level 2  a cell's 8 group averages from the averages of the 3×3×3 cells around it;
//   level 1  its 64 voxels from the decoded group averages of the 4×4×4 groups around it
//            (its own 2×2×2 and the adjacent groups of its 26 neighbours).
// Per axis, both levels split a value a with neighbours p (before) and n (after) into the two
// halves a ∓ (n − p)/8: exact for linear data, mean-preserving (the halves average to a), so a
// cell's average and a group's average stay what they were, and the details (Haar, as before)
// only correct what the prediction missed. The three axes are applied in turn (groups: x, y,
// z; voxels: z, y, x, the order the decoder vectorizes), a tensor product, so trilinear data
// is predicted exactly.
//
// Everything is float arithmetic in one fixed order, written once and used by both the encoder
// and the decoder: the encoder's residuals are against the very predictions the decoder makes,
// on every machine.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

namespace zc::codec {

// Averages (voxel units) of the 3×3×3 cells around a cell, x fastest (index 13: the cell itself)
// → the predicted averages of its 8 groups, index gx + 2gy + 4gz.
void PredictGroups(const float* cell_averages27, float* groups8);

// Group averages of the 4×4×4 groups around a cell, x fastest (its own groups at 1..2 on each
// axis) → its predicted voxels, 4×4×4 x fastest.
void PredictVoxels(const float* groups64, float* voxels64);

// A cell's decoded group averages: the prediction from its neighbourhood's averages plus its
// level-2 residual, given as the Haar synthesis sums Σₖ (−1)^popcount(k & g) Tₖ of its
// dequantized level-2 codes (k = 1..7; null: no residual): groups[g] = prediction + sum / 64.
void DecodedGroups(const float* cell_averages27, const int32_t* level2_sums8, float* groups8);

// The averages of the 3×3×3 cells around grid cell c (x fastest, index 13: c itself),
// coordinates clamped to the grid, of channel ch: from every cell's averages in grid order,
// channels interleaved, averages[(x + grid[0]·(y + grid[1]·z))·channels + ch]. The encoder's
// and the decoder's one gather.
inline void GatherAverages27(const float* averages, const int64_t* grid, int channels, int ch,
                             const int64_t* c, float* out) {
  if (c[0] > 0 && c[1] > 0 && c[2] > 0 && c[0] + 1 < grid[0] && c[1] + 1 < grid[1] &&
      c[2] + 1 < grid[2]) {
    // Away from the grid's faces (most cells): nine runs of three.
    const int64_t sy = grid[0] * channels, sz = grid[1] * sy;
    const float* a = averages + (c[0] + grid[0] * (c[1] + grid[1] * c[2])) * channels + ch;
    for (int dz = -1, n = 0; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy, n += 3) {
        const float* row = a + dz * sz + dy * sy;
        out[n] = row[-channels];
        out[n + 1] = row[0];
        out[n + 2] = row[channels];
      }
    return;
  }
  for (int dz = -1, n = 0; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx, ++n) {
        const int64_t x = std::clamp<int64_t>(c[0] + dx, 0, grid[0] - 1),
                      y = std::clamp<int64_t>(c[1] + dy, 0, grid[1] - 1),
                      z = std::clamp<int64_t>(c[2] + dz, 0, grid[2] - 1);
        out[n] = averages[(x + grid[0] * (y + grid[1] * z)) * channels + ch];
      }
}

// Entry (ex, ey, ez) of an E×E×E group lattice away from the grid's faces: its cell among the
// 3×3×3 around (x fastest) and its group there. Index e on an axis is global group
// 2c − E/2 + 1 + e: cell offset ⌊(e − E/2 + 1) / 2⌋, group bit (e − E/2 + 1) mod 2.
template <int E>
inline constexpr auto kLatticeCell = [] {
  std::array<uint8_t, E * E * E> t{};
  auto o = [](int e) { return (e - E / 2 + 1 + 2) / 2; };  // offset + 1
  for (int at = 0; at < E * E * E; ++at)
    t[at] = static_cast<uint8_t>(o(at % E) + 3 * o(at / E % E) + 9 * o(at / (E * E)));
  return t;
}();
template <int E>
inline constexpr auto kLatticeGroup = [] {
  std::array<uint8_t, E * E * E> t{};
  auto b = [](int e) { return (e - E / 2 + 1 + 2) % 2; };
  for (int at = 0; at < E * E * E; ++at)
    t[at] = static_cast<uint8_t>(b(at % E) + 2 * b(at / E % E) + 4 * b(at / (E * E)));
  return t;
}();

// The E×E×E group lattice around grid cell c (E = 4: what its voxels are predicted from; E = 6:
// every group of the 3×3×3 cells around it), one channel's groups at lattice[ch·E³ + ...], x
// fastest: index e on an axis is global group 2c − E/2 + 1 + e, clamped to the grid (a boundary
// group stands in for the missing one). groups_of(x, y, z) returns grid cell (x, y, z)'s decoded
// groups (channel-major, 8 each); it is asked once per cell of the 3×3×3 around c that feeds
// the lattice, and what it returns must stay valid until the gather returns.
template <int E, typename GroupsOf>
void GatherLattice(const int64_t* c, const int64_t* grid, int channels, GroupsOf&& groups_of,
                   float* lattice) {
  constexpr int kEntries = E * E * E;
  if (channels == 1 && c[0] > 0 && c[1] > 0 && c[2] > 0 && c[0] + 1 < grid[0] &&
      c[1] + 1 < grid[1] && c[2] + 1 < grid[2]) {
    // Away from the grid's faces (most cells): a fixed map.
    const float* n[27];
    for (int oz = 0, i = 0; oz < 3; ++oz)
      for (int oy = 0; oy < 3; ++oy)
        for (int ox = 0; ox < 3; ++ox, ++i)
          n[i] = groups_of(c[0] + ox - 1, c[1] + oy - 1, c[2] + oz - 1);
#pragma GCC unroll 216
    for (int at = 0; at < kEntries; ++at)
      lattice[at] = n[kLatticeCell<E>[at]][kLatticeGroup<E>[at]];
    return;
  }
  // Per axis and neighbour offset (−1, 0, 1): the lattice indices it feeds and their group bit.
  int count[3][3] = {}, index[3][3][E], bit[3][3][E];
  for (int a = 0; a < 3; ++a)
    for (int e = 0; e < E; ++e) {
      int64_t g = 2 * c[a] - E / 2 + 1 + e;
      g = g < 0 ? 0 : (g > 2 * grid[a] - 1 ? 2 * grid[a] - 1 : g);
      const int o = static_cast<int>((g >> 1) - c[a]) + 1;
      index[a][o][count[a][o]] = e;
      bit[a][o][count[a][o]++] = static_cast<int>(g & 1);
    }
  for (int oz = 0; oz < 3; ++oz)
    for (int oy = 0; oy < 3; ++oy)
      for (int ox = 0; ox < 3; ++ox) {
        if (!count[0][ox] || !count[1][oy] || !count[2][oz]) continue;
        const float* groups = groups_of(c[0] + ox - 1, c[1] + oy - 1, c[2] + oz - 1);
        for (int iz = 0; iz < count[2][oz]; ++iz)
          for (int iy = 0; iy < count[1][oy]; ++iy)
            for (int ix = 0; ix < count[0][ox]; ++ix) {
              const int at = index[0][ox][ix] + E * index[1][oy][iy] + E * E * index[2][oz][iz];
              const int g = bit[0][ox][ix] + 2 * bit[1][oy][iy] + 4 * bit[2][oz][iz];
              for (int ch = 0; ch < channels; ++ch)
                lattice[kEntries * ch + at] = groups[8 * ch + g];
            }
      }
}

// The post-filter across a lossy file's cell faces: on each face, for each of its 16 voxels, the
// cell's boundary voxel p0 and the one inside it p1 (decoded), and the neighbour's first two q0,
// q1 as predicted (the neighbour's residual is not at hand), the boundary voxel takes
// weight · clamp((3(q0 − p0) − (q1 − p1)) / 8, ±clip) — zero for linear data — where the step
// looks like a coding artifact: |p0 − q0| < alpha, |p1 − p0| < beta, |q1 − q0| < beta. Axes
// and faces add their corrections, each computed from the unfiltered values. weight 0: off.
struct Deblocking {
  float alpha = 0, beta = 0, clip = 0, weight = 0;
};

// The cells around grid cell c whose groups decode it, and where each of its 6×6×6 lattice's
// entries comes from: lattice index l (0..5) on an axis is global group 2c − 2 + l, clamped to
// the grid (a boundary group stands in for the missing one), in the cell at offset[axis][l]
// (−1, 0, 1) as group bit bit[axis][l]. The caller fills groups[(ox + 1) + 3(oy + 1) + 9(oz + 1)]
// for every `needed` neighbour with that cell's decoded groups (channel-major, 8 each).
struct Neighbourhood {
  int offset[3][6], bit[3][6];
  uint32_t needed = 0;    // bit i: groups[i] is read
  bool standard = false;  // away from the grid's faces: index l is offset l / 2 − 1, bit l & 1
  const float* groups[27] = {};
  Neighbourhood(const int64_t* c, const int64_t* grid);
};

// A lossy cell's voxels of one channel: the predicted field around it (z, then y, then x, as
// PredictVoxels, whose bits its own voxels have), its level-1 residual sums added (null: none),
// its faces deblocked against the neighbours' predicted voxels, round(·) clamped to [lo, hi].
void ReconstructPredicted(const Neighbourhood& around, int channel, const int32_t* level1_sums64,
                          const Deblocking& filter, int32_t lo, int32_t hi, int32_t* out64);

// A cell average as the predictor reads it: a cell sum T₀ (64 samples) in voxel units.
inline float CellAverageOf(int32_t cell_sum) {
  return static_cast<float>(cell_sum) * (1.0f / 64.0f);
}

}  // namespace zc::codec
