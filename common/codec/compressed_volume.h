// Random access to a zero-bit encoded volume: voxel decode, cell decode and the min–max
// octree. The object only *views* its sections (a memory-mapped .zcv or an encoder's output);
// decoded cells are cached by a separate CellCache (cell_cache.h), never here.
//
// In a lossy file a cell's voxels depend on its own record and on the averages and level-2
// details of the 3×3×3 cells around it (lifting.h). CellDecoder remembers those per thread, so
// decoding many cells costs about one record each; this class's own Decode* methods work them
// out every call (for a few cells, tests and tools). Opening a lossy file keeps every cell's
// average as a float (4 bytes a cell per channel: 1/16 of a 16-bit volume's bytes).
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
  bool predicted() const { return info_.predictor == Predictor::kLifting; }

  // Codec-channel sample of voxel (i, j, k). Coordinates must be inside the volume.
  int32_t DecodeVoxel(int64_t i, int64_t j, int64_t k, int channel = 0) const;

  // Decodes cell `cell` of block `block` into out[channel * 64 + x + 4y + 16z].
  void DecodeCell(int64_t block, int cell, int32_t* out) const;

  // Decodes a cell into render values: scalar volumes give 64 floats (samples); RGB volumes
  // give 64 × 4 floats (R, G, B, luma4) interleaved.
  void DecodeCellValues(int64_t block, int cell, float* out) const;
  int ValuesPerVoxel() const { return info_.IsRgb() ? 4 : 1; }

  // A null cell has no record: no detail survived (in a lossy file it is its prediction).
  bool CellIsNull(int64_t block, int cell) const {
    return ((blocks_[block].nonnull >> cell) & 1) == 0;
  }
  // The value every voxel of a null cell reconstructs to in a file without prediction: its
  // average, rounded and clamped. (Lossy files' null cells are not constant.)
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

  // The cell grid (4 cells per block on each axis, padding included) and a cell's key in it.
  std::array<int64_t, 3> cell_grid() const {
    return {4 * block_counts_[0], 4 * block_counts_[1], 4 * block_counts_[2]};
  }
  // Decoded group averages of cell (cx, cy, cz) of the grid: out[channel * 8 + g] (lifting.h).
  void CellGroups(int64_t cx, int64_t cy, int64_t cz, float* out) const;

 private:
  friend class CellDecoder;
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
  // corrupt positions). t and d start zeroed; with `level1` false only t is read.
  template <int C>
  void ParseCell(const BlockLayout& b, int cell, int32_t (*t)[8], int32_t (*d)[72],
                 bool level1 = true) const;
  void ParseBlocks(std::span<const uint8_t> block_table);
  void ParseOctree(std::span<const uint8_t> octree);
  int32_t Average(const BlockLayout& b, int cell, int channel) const;
  // A lossy cell's voxels from its record and the groups of the 3×3×3 cells around it:
  // groups_of(cx, cy, cz) returns a grid cell's CellGroups (valid until its next call).
  template <typename GroupsOf>
  void DecodePredicted(int64_t block, int cell, GroupsOf&& groups_of, int32_t* out) const;
  void DecodeUnpredicted(int64_t block, int cell, int32_t* out) const;
  void ToValues(const int32_t* samples, float* out) const;
  // Lossy files: every grid cell's average as the predictor reads it (CellAverageOf), in grid
  // order with channels interleaved (GatherAverages27), so a cell's groups read their 27
  // averages from a few neighbouring runs instead of parsing them out of up to 8 blocks.
  void BuildAverages();

  VolumeInfo info_;
  std::string source_;
  std::span<const uint8_t> payload_;
  std::array<int64_t, 3> block_counts_{};
  std::vector<BlockLayout> blocks_;
  std::vector<OctreeLevels> octree_;
  std::vector<float> averages_;
};

// Decodes the cells of one CompressedVolume on one thread (not thread-safe), remembering the
// group averages of the last cells met: in a lossy file each cell's groups serve the 27 decodes
// around it. The table is direct-mapped by grid position, a 2^k × 2^k × 2^k box of cells
// (2^table_log2 in all, k = table_log2 / 3) wrapped over the grid, so a cell's neighbours lie in
// a few runs of neighbouring slots, one cache line each. Results equal CompressedVolume's.
class CellDecoder {
 public:
  explicit CellDecoder(const CompressedVolume& volume, int table_log2 = 15);
  void DecodeCell(int64_t block, int cell, int32_t* out);
  void DecodeCellValues(int64_t block, int cell, float* out);
  int32_t DecodeVoxel(int64_t i, int64_t j, int64_t k, int channel = 0);
  // Cells whose groups were worked out (not found in the table).
  uint64_t groups_computed() const { return groups_computed_; }

 private:
  const float* Groups(int64_t cx, int64_t cy, int64_t cz);
  const CompressedVolume& volume_;
  std::array<int64_t, 3> grid_;
  int edge_log2_;
  int64_t edge_mask_;
  size_t slot_floats_;        // a key's 2 floats, then 8 groups per channel, to a cache line
  std::vector<float> table_;  // per slot: the cell's key (int64), then its groups
  uint64_t groups_computed_ = 0;
};

// YCoCg-R → RGB (each clamped to 0..255).
void YCoCgToRgb(int32_t y, int32_t co, int32_t cg, int32_t* r, int32_t* g, int32_t* b);
void RgbToYCoCg(int32_t r, int32_t g, int32_t b, int32_t* y, int32_t* co, int32_t* cg);

}  // namespace zc::codec
