// The zero-bit encoded volume: geometry constants, header fields and the per-block layout.
// The on-disk container (.zcv) is described in zcv_file.h; this file is what both the encoder
// and the decoder agree on.
//
// Samples. The codec works on integer samples per channel:
//   u8, u16, i16   the stored values themselves;
//   f32            16-bit fixed point: q = round((v − vmin) / (vmax − vmin) · 65535), and back
//                  v = vmin + q · (vmax − vmin) / 65535 (≥ 96 dB PSNR over the value range);
//   RGB (3 × u8)   YCoCg-R (reversible): Co = R − B, t = B + (Co >> 1), Cg = G − t, Y = t + (Cg >>
//   1).
// Data units of a scalar sample q: q · sample_scale + sample_offset (which folds in the file's
// rescale slope/intercept and the f32 mapping). RGB volumes classify by luma4 = R + 2G + B
// (0..1020, data value = luma4 / 4).
//
// Blocks and cells. The volume is tiled by 16³ unit blocks (edge blocks padded by replicating
// the last voxel); a block holds 64 cells of 4³ voxels, ordered supercell-major: cell index
// c = 8·s + l, with supercell s = sx + 2sy + 4sz (sx = cx >> 1) and l = (cx&1) + 2(cy&1) + 4(cz&1).
// A cell has 63 detail positions: 0..6 are the level-2 details T_1..T_7, 7 + 7g + (k − 1) the
// level-1 details S_k of group g.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "common/volume/volume.h"

namespace zc::codec {

inline constexpr int kBlockEdge = 16;
inline constexpr int kCellEdge = 4;
inline constexpr int kCellsPerBlock = 64;
inline constexpr int kVoxelsPerCell = 64;
inline constexpr int kDetailsPerCell = 63;
inline constexpr int kLevel2Details = 7;
inline constexpr int kLevel1Details = 56;
inline constexpr int kFixedPointMax = 65535;  // f32 mapping

// Cell index within a block from cell coordinates 0..3 and back.
constexpr int CellIndex(int cx, int cy, int cz) {
  return 8 * ((cx >> 1) + 2 * (cy >> 1) + 4 * (cz >> 1)) + ((cx & 1) + 2 * (cy & 1) + 4 * (cz & 1));
}
constexpr std::array<int, 3> CellCoords(int c) {
  const int s = c >> 3, l = c & 7;
  return {2 * (s & 1) + (l & 1), 2 * ((s >> 1) & 1) + ((l >> 1) & 1),
          2 * ((s >> 2) & 1) + ((l >> 2) & 1)};
}

// How the details of a file's cells were taken: of the voxels themselves (plain Haar, the
// lossless end), or of their residual against the smooth prediction of lifting.h (lossy files).
enum class Predictor : uint8_t { kNone = 0, kLifting = 1 };

// Everything the header says about the volume and how it was encoded.
struct VolumeInfo {
  std::array<int64_t, 3> dims{};
  std::array<double, 3> spacing{1, 1, 1};
  volume::VoxelType voxel_type = volume::VoxelType::kU8;
  int channels = 1;
  double rescale_slope = 1.0, rescale_intercept = 0.0;  // from the source file
  double fixed_scale = 1.0, fixed_offset = 0.0;         // f32 fixed-point mapping (stored units)
  std::array<int32_t, 3> sample_min{}, sample_max{};    // per codec channel, of the original
  double data_min = 0.0, data_max = 0.0;  // original values in data units (scalar or luma)
  // The index → RAS world affine (volume::Volume's, orientation.h) when the source had one.
  bool has_orientation = false;
  std::array<double, 16> orientation{};
  volume::OrientationSource orientation_source = volume::OrientationSource::kNone;
  // Codec parameters.
  double target = 0.07;   // requested fraction of detail coefficients kept
  bool lossless = false;  // target 100%: every coefficient exact
  Predictor predictor = Predictor::kNone;
  // The quality `compress --psnr` / `--max-error` asked for when it chose the target (0: the
  // target was given).
  double requested_psnr_db = 0.0, requested_max_error = 0.0;
  // The decoder's post-filter across cell faces (lifting.h Deblocking; sample units, weight 0:
  // off), chosen by the encoder from its threshold.
  float deblock_alpha = 0, deblock_beta = 0, deblock_clip = 0, deblock_weight = 0;
  double threshold = 0.0;      // orthonormal magnitude; details with magnitude > threshold kept
  int32_t step_level1 = 1;     // quantization step of level-1 detail sums
  int32_t step_level2 = 1;     // quantization step of level-2 detail sums
  int average_shift = 0;       // cell sums T_0 are stored as round(T_0 / 2^shift)
  uint64_t details_total = 0;  // detail coefficients of the real voxels (voxels · 63/64)
  uint64_t details_kept = 0;
  // Measured error of the encoding against the original, in data units (scalar or luma).
  double rmse = 0.0, psnr_db = 0.0, max_abs_error = 0.0;
  // Histogram of original data values over [data_min, data_max].
  std::array<uint64_t, 256> histogram{};

  std::array<int64_t, 3> BlockCounts() const {
    return {(dims[0] + 15) / 16, (dims[1] + 15) / 16, (dims[2] + 15) / 16};
  }
  int64_t BlockCount() const {
    const auto b = BlockCounts();
    return b[0] * b[1] * b[2];
  }
  int CodecChannels() const { return channels; }
  bool IsRgb() const { return channels == 3; }
  // Scalar sample (or luma4 for RGB) → data units.
  double SampleScale() const { return IsRgb() ? 0.25 : fixed_scale * rescale_slope; }
  double SampleOffset() const {
    return IsRgb() ? 0.0 : fixed_offset * rescale_slope + rescale_intercept;
  }
  int64_t UncompressedBytes() const {
    return dims[0] * dims[1] * dims[2] * static_cast<int64_t>(volume::VoxelTypeBytes(voxel_type)) *
           channels;
  }
};

// Per-block table entry (16 bytes on disk).
struct BlockEntry {
  uint64_t offset = 0;         // byte offset of the block record in the payload
  uint64_t nonnull_cells = 0;  // bit c set: cell c has at least one surviving detail
};

// Per-block min–max octree of reconstructed scalar values (luma4 for RGB), each range covering
// the one-voxel rim a trilinear sample of the region reads. On disk, 48 bytes per block: the
// block's min and max (int32 each); per supercell one byte (low nibble min code, high nibble
// max code on a 15-step scale of the block's range); per cell one nibble (2-bit min and max
// codes on a 3-step scale of its supercell's decoded range). Every code rounds outward, so a
// decoded range always encloses the true one.
inline constexpr size_t kBlockEntryBytes = 16;
inline constexpr int kSupercellCodeLevels = 15;
inline constexpr int kCellCodeLevels = 3;
inline constexpr size_t kOctreeEntryBytes = 8 + 8 + kCellsPerBlock / 2;

// Decodes a code back to a bound on a `levels`-step scale of [lo, hi].
inline int32_t RangeCodeMin(int32_t lo, int32_t hi, int code, int levels) {
  const int64_t r = static_cast<int64_t>(hi) - lo;
  return static_cast<int32_t>(lo + (code * r) / levels);
}
inline int32_t RangeCodeMax(int32_t lo, int32_t hi, int code, int levels) {
  const int64_t r = static_cast<int64_t>(hi) - lo;
  return static_cast<int32_t>(lo + (code * r + levels - 1) / levels);
}
// Codes (min code, max code) for [cmin, cmax] ⊆ [lo, hi], rounded outward.
inline std::array<int, 2> RangeEncode(int32_t lo, int32_t hi, int32_t cmin, int32_t cmax,
                                      int levels) {
  const int64_t r = static_cast<int64_t>(hi) - lo;
  if (r == 0) return {0, 0};
  return {static_cast<int>(((static_cast<int64_t>(cmin) - lo) * levels) / r),
          static_cast<int>(((static_cast<int64_t>(cmax) - lo) * levels + r - 1) / r)};
}

}  // namespace zc::codec
