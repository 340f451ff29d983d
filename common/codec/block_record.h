// Bit layout of one block record in the payload (all fields LSB-first, see bits.h). A block is
// 8 supercells (2×2×2 cells, 8³ voxels); each supercell's data is one contiguous *segment*, so a
// random voxel touches one segment (about a cache line at 7%) after the block's header.
//
//   base[c]        32 bits per codec channel   smallest stored cell average of the block
//   avg_width       5 bits                     bits per stored average (offset from base)
//   w2, w1          5 bits each                bits per level-2 / level-1 detail code
//   dir_width       5 bits                     bits per directory entry
//   directory      7 · dir_width               start of segments 1..7, relative to segment 0
//   segment s (s = 0..7), cells 8s..8s+7:
//     averages     8 · C · avg_width           cell order, channels inner
//     cell headers 9 bits per non-null cell    n2 (3 bits, 0..7), n1 (6 bits, 0..56)
//     records      per non-null cell, in cell order:
//       L2 positions   rank of the n2 positions among 7, RankBits(7, n2) bits (positions.h)
//       L1 positions   rank of the n1 positions among 56 (0..55), RankBits(56, n1) bits
//       L2 codes       n2 × C × w2 (two's complement, position order, channels inner)
//       L1 codes       n1 × C × w1
// In a lossy file (VolumeInfo::predictor) the codes are the details of the residual against the
// smooth prediction of lifting.h; in a lossless one, of the voxels themselves.
#pragma once

#include <cstdint>

#include "common/codec/positions.h"

namespace zc::codec {

inline constexpr int kBaseBits = 32;
inline constexpr int kWidthBits = 5;
inline constexpr int kCellHeaderBits = 9;
inline constexpr int kSupercells = 8;

constexpr int Level2PositionBits(int n2) {
  return RankBits(7, n2);
}
constexpr int Level1PositionBits(int n1) {
  return RankBits(56, n1);
}
inline int64_t RecordBits(int n2, int n1, int channels, int w2, int w1) {
  return Level2PositionBits(n2) + Level1PositionBits(n1) +
         static_cast<int64_t>(channels) *
             (static_cast<int64_t>(n2) * w2 + static_cast<int64_t>(n1) * w1);
}
inline int64_t BlockHeaderBits(int channels) {
  return kBaseBits * channels + 4 * kWidthBits;
}

}  // namespace zc::codec
