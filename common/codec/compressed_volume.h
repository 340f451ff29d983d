// Random access to a zero-bit encoded volume: voxel decode, cell decode and the min–max
// octree. The object only *views* its sections (a memory-mapped .zcv or an encoder's output);
// decoded cells are cached by a separate CellCache (cell_cache.h), never here.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/codec/format.h"

namespace zc::codec {

struct SampleRange {
  int32_t min = 0, max = 0;
};

class CompressedVolume {
 public:
  // Validates the block table and every block record's extent against the payload (throws
  // zc::Error naming `source` and the section). `octree` may be empty while the encoder
  // builds it; then the range queries must not be used.
  CompressedVolume(VolumeInfo info, std::span<const uint8_t> block_table,
                   std::span<const uint8_t> octree, std::span<const uint8_t> payload,
                   std::string source);

  const VolumeInfo& info() const { return info_; }
  const std::string& source() const { return source_; }
  int64_t block_count() const { return static_cast<int64_t>(blocks_.size()); }
  const std::array<int64_t, 3>& block_counts() const { return block_counts_; }
  int64_t BlockIndex(int64_t bx, int64_t by, int64_t bz) const {
    return bx + block_counts_[0] * (by + block_counts_[1] * bz);
  }
  bool has_octree() const { return !octree_.empty(); }

  // Codec-channel sample of voxel (i, j, k), decoded directly (no cache). Coordinates must be
  // inside the volume.
  int32_t DecodeVoxel(int64_t i, int64_t j, int64_t k, int channel = 0) const;

  // Decodes cell `cell` of block `block` into out[channel * 64 + x + 4y + 16z].
  void DecodeCell(int64_t block, int cell, int32_t* out) const;

  // Decodes a cell into render values: scalar volumes give 64 floats (samples); RGB volumes
  // give 64 × 4 floats (R, G, B, luma4) interleaved.
  void DecodeCellValues(int64_t block, int cell, float* out) const;
  int ValuesPerVoxel() const { return info_.IsRgb() ? 4 : 1; }

  bool CellIsNull(int64_t block, int cell) const {
    return ((blocks_[block].nonnull >> cell) & 1) == 0;
  }
  // The value every voxel of a null cell reconstructs to: its average, rounded and clamped.
  int32_t NullCellValue(int64_t block, int cell, int channel = 0) const;

  // Conservative ranges of reconstructed scalar samples (luma4 for RGB), rim included.
  SampleRange BlockRange(int64_t block) const { return {octree_[block].min, octree_[block].max}; }
  SampleRange SupercellRange(int64_t block, int supercell) const {
    return octree_[block].supercells[supercell];
  }
  SampleRange CellRange(int64_t block, int cell) const {
    const auto& o = octree_[block];
    const SampleRange& s = o.supercells[cell >> 3];
    const uint8_t code = o.codes[cell];
    return {RangeCodeMin(s.min, s.max, code & 3, kCellCodeLevels),
            RangeCodeMax(s.min, s.max, code >> 2, kCellCodeLevels)};
  }

  // Sizes of the parts of the encoding, for `inspect` and benchmarks.
  struct PartSizes {
    uint64_t block_table = 0, octree = 0, payload = 0;
    uint64_t block_headers_bits = 0, averages_bits = 0, cell_headers_bits = 0, directory_bits = 0,
             positions_bits = 0, codes_bits = 0;
    uint64_t null_cells = 0, cells = 0;
  };
  PartSizes MeasureParts() const;

 private:
  // One cache line per block: where its segments start and how wide its fields are.
  struct alignas(64) BlockLayout {
    uint64_t bit_base = 0;  // absolute bit offset of segment 0 in the payload
    uint64_t nonnull = 0;
    std::array<int32_t, 3> base{};
    uint8_t avg_width = 0, w2 = 0, w1 = 0, dir_width = 0;
    std::array<uint32_t, 8> segment{};  // segment starts, relative to bit_base
  };
  struct OctreeLevels {
    int32_t min = 0, max = 0;
    std::array<uint8_t, kCellsPerBlock> codes{};
    std::array<SampleRange, 8> supercells{};
  };

  // Bit offset (absolute) of the record of non-null cell `cell`, and its header fields.
  void LocateRecord(const BlockLayout& b, int cell, uint64_t* record_bit, int* n2, int* n1) const;
  // A non-null cell's coefficients for C codec channels: t[ch][k] the level-2 sums (t[ch][0]
  // the cell sum), d[ch][8k + g] the level-1 sums S_k of group g (k = 1..7; slot 64 takes
  // corrupt positions). t and d start zeroed.
  template <int C>
  void ParseCell(const BlockLayout& b, int cell, int32_t (*t)[8], int32_t (*d)[72]) const;
  void ParseBlocks(std::span<const uint8_t> block_table);
  void ParseOctree(std::span<const uint8_t> octree);
  int32_t Average(const BlockLayout& b, int cell, int channel) const;

  VolumeInfo info_;
  std::string source_;
  std::span<const uint8_t> payload_;
  std::array<int64_t, 3> block_counts_{};
  std::vector<BlockLayout> blocks_;
  std::vector<OctreeLevels> octree_;
};

// YCoCg-R → RGB (each clamped to 0..255).
void YCoCgToRgb(int32_t y, int32_t co, int32_t cg, int32_t* r, int32_t* g, int32_t* b);
void RgbToYCoCg(int32_t r, int32_t g, int32_t b, int32_t* y, int32_t* co, int32_t* cg);

}  // namespace zc::codec
