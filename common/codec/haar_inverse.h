// The inverse Haar transform of one 4³ cell (a lossless file's cells, a lossy file's level-1
// residual) from its dense coefficients, in integer arithmetic that wraps alike on every
// instruction set, so every CPU gives the same voxels. Internal to the codec.
#pragma once

#include <cstdint>

namespace zc::codec {

// A cell's dense coefficients: t[0..7] the level-2 sums (t[0] the cell sum), d[8k + g]
// (k = 1..7) the level-1 detail sums S_k of group g; slot 64 of d takes corrupt positions.
inline constexpr int kDenseSlots = 72;

// The cell's voxels (x fastest), rounded and clamped to [lo, hi].
void InverseCell(const int32_t* t, const int32_t* d, int32_t lo, int32_t hi, int32_t* out);
void InverseCellToFloat(const int32_t* t, const int32_t* d, int32_t lo, int32_t hi, float* out);

// The level-1 synthesis sums of d (d[8k + g] = S_k of group g, k = 1..7), per voxel x fastest:
// Σₖ (−1)^popcount(k & e) S_k for voxel e of group g.
void Level1Sums(const int32_t* d, int32_t* out);

}  // namespace zc::codec
