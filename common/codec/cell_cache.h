// A bounded cache of decoded cells, one per rendering thread (not thread-safe by design:
// threads never share one, so lookups take no locks). Storage stays in CompressedVolume; the
// cache is a policy over it: 2-way set-associative, least recently used way replaced.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <vector>

#include "common/codec/compressed_volume.h"

namespace zc::codec {

class CellCache {
 public:
  static constexpr size_t kDefaultBytes = size_t{16} << 20;  // DESIGN §6: 16 MiB per thread

  explicit CellCache(const CompressedVolume& volume, size_t capacity_bytes = kDefaultBytes);

  // Decoded values of the cell (CompressedVolume::DecodeCellValues layout); the pointer stays
  // valid until the next Get.
  const float* Get(int64_t block, int cell) {
    const uint64_t key =
        static_cast<uint64_t>(block) * kCellsPerBlock + static_cast<uint64_t>(cell);
    // The block picks a run of 64 sets (hashed), the cell its set in the run: a block's cells
    // lie side by side, as in an uncompressed volume, not scattered over the cache (with a
    // hash of the whole key a warm frame took 1.10× the uncompressed source's time, 1.05×
    // with this; docs/render.md).
    const size_t set = static_cast<size_t>(
        ((Hash(static_cast<uint64_t>(block)) << 6) | static_cast<uint64_t>(cell)) & set_mask_);
    Way* w = &ways_[2 * set];
    if (w[0].key == key) {
      ++hits_;
      lru_[set] = 1;
      return Slot(2 * set);
    }
    if (w[1].key == key) {
      ++hits_;
      lru_[set] = 0;
      return Slot(2 * set + 1);
    }
    return Miss(block, cell, key, set);
  }

  uint64_t hits() const { return hits_; }
  uint64_t misses() const { return misses_; }  // = cells decoded
  void ResetCounters() { hits_ = misses_ = 0; }
  size_t capacity_cells() const { return ways_.size(); }

 private:
  struct Way {
    uint64_t key = ~uint64_t{0};
  };
  static uint64_t Hash(uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdull;
    k ^= k >> 29;
    return k;
  }
  float* Slot(size_t way) { return values_.get() + way * stride_; }
  const float* Miss(int64_t block, int cell, uint64_t key, size_t set);

  const CompressedVolume& volume_;
  size_t stride_;
  uint64_t set_mask_;
  std::vector<Way> ways_;
  std::vector<uint8_t> lru_;  // per set: the way to replace next
  struct Free {
    void operator()(float* p) const { std::free(p); }
  };
  std::unique_ptr<float, Free> values_;  // left uninitialized: pages are touched only when used
  uint64_t hits_ = 0, misses_ = 0;
};

}  // namespace zc::codec
