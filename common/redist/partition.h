// Partitioning a volume for the redistribution baseline: the volume's 16³ blocks, in linear
// order (x fastest, then y, z), split into `count` runs of equal length to within one block —
// equal sub-volumes of whole blocks, each a slab (or a few) along z. The owner of a part holds
// every cell of its blocks decoded (uncompressed, as the baseline's workers hold raw voxels);
// cells travel between peers in the compact integer form of CellReply.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/codec/compressed_volume.h"

namespace zc::redist {

struct Part {
  uint32_t index = 0;  // = count: a worker that owns no part (it only fetches)
  uint32_t count = 1;
};

// First block of part `index` of `count` over `blocks` blocks: ceil(index · blocks / count).
inline int64_t PartBegin(int64_t blocks, uint32_t index, uint32_t count) {
  return (blocks * index + count - 1) / count;
}
// The part that owns `block`: floor(block · count / blocks) (so PartBegin(owner) ≤ block).
inline uint32_t OwnerOf(int64_t block, int64_t blocks, uint32_t count) {
  return static_cast<uint32_t>(block * count / blocks);
}

// The decoded cells of one part, held in memory as the renderer reads them (floats).
class OwnedCells {
 public:
  // Decodes every cell of the part's blocks on `threads` threads (0 = hardware threads).
  OwnedCells(const codec::CompressedVolume& volume, Part part, int threads);
  Part part() const { return part_; }
  bool Owns(int64_t block) const { return block >= begin_ && block < end_; }
  int64_t begin() const { return begin_; }
  int64_t end() const { return end_; }
  int values_per_cell() const { return values_per_cell_; }
  const float* Cell(int64_t block, int cell) const {
    return values_.data() + (static_cast<size_t>(block - begin_) * codec::kCellsPerBlock +
                             static_cast<size_t>(cell)) *
                                static_cast<size_t>(values_per_cell_);
  }
  size_t bytes() const { return values_.size() * sizeof(float); }

 private:
  Part part_;
  int64_t begin_ = 0, end_ = 0;
  int values_per_cell_ = 64;
  std::vector<float> values_;
};

// Appends one cell as CellReply lays it out: a width byte (2 = uint16 when every value fits,
// else 4 = int32), then the values little-endian. The values are the codec's decoded integers.
void PackCell(const float* values, int count, std::string& out);
// Reads one cell at data[at...] into values and advances `at`. Throws zc::Error when the data
// is short or the width byte is not 2 or 4.
void UnpackCell(std::string_view data, size_t& at, float* values, int count);

}  // namespace zc::redist
