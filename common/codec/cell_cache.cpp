#include "common/codec/cell_cache.h"

#include <algorithm>
#include <bit>

namespace zc::codec {

CellCache::CellCache(const CompressedVolume& volume, size_t capacity_bytes)
    : volume_(volume), stride_(static_cast<size_t>(kVoxelsPerCell * volume.ValuesPerVoxel())) {
  const size_t per_cell = stride_ * sizeof(float) + sizeof(Way);
  size_t sets = std::max<size_t>(1, capacity_bytes / per_cell / 2);
  sets = std::bit_floor(sets);
  set_mask_ = sets - 1;
  ways_.resize(2 * sets);
  lru_.assign(sets, 0);
  values_.reset(new float[2 * sets * stride_]);
}

const float* CellCache::Miss(int64_t block, int cell, uint64_t key, size_t set) {
  ++misses_;
  const size_t way = 2 * set + lru_[set];
  lru_[set] ^= 1;
  ways_[way].key = key;
  float* out = Slot(way);
  volume_.DecodeCellValues(block, cell, out);
  return out;
}

}  // namespace zc::codec
