#include "common/codec/cell_cache.h"

#include <sys/mman.h>

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <new>

namespace zc::codec {

CellCache::CellCache(const CompressedVolume& volume, size_t capacity_bytes)
    : volume_(volume), stride_(static_cast<size_t>(kVoxelsPerCell * volume.ValuesPerVoxel())) {
  const size_t per_cell = stride_ * sizeof(float) + sizeof(Way);
  size_t sets = std::max<size_t>(1, capacity_bytes / per_cell / 2);
  sets = std::bit_floor(sets);
  set_mask_ = sets - 1;
  ways_.resize(2 * sets);
  lru_.assign(sets, 0);
  // In 2 MiB pages where the kernel offers them (transparent huge pages on request): the
  // slots of neighbouring cells lie anywhere in the cache, and with 4 KiB pages a brick's
  // 8 cells cost up to 8 TLB misses.
  const size_t bytes = 2 * sets * stride_ * sizeof(float);
  constexpr size_t kHuge = size_t{2} << 20;
  void* p = nullptr;
  if (bytes >= kHuge) {
    if (posix_memalign(&p, kHuge, (bytes + kHuge - 1) / kHuge * kHuge) != 0) throw std::bad_alloc();
    ::madvise(p, bytes, MADV_HUGEPAGE);  // advice only: 4 KiB pages if refused
  } else {
    p = std::malloc(bytes);
    if (!p) throw std::bad_alloc();
  }
  values_.reset(static_cast<float*>(p));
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
