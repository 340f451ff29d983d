// A bounded cache of decoded cells, one per rendering thread (not thread-safe by design:
// threads never share one, so lookups take no locks). Storage stays in CompressedVolume; the
// cache is a policy over it: 2-way set-associative, least recently used way replaced. It starts
// with half its budget and takes the whole once it has decoded twice as many cells as it holds
// (a working set that does not fit: the next frames find them). Beside the sets, two bits per
// cell of the volume say which way holds it (a quarter byte per cell: 1.5 MB for the
// Visible-Man size), so a lookup reads neither keys nor tags.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <vector>

#include "common/codec/compressed_volume.h"
#include "common/util/memory.h"

namespace zc::codec {

class CellCache {
 public:
  static constexpr size_t kDefaultBytes = size_t{16} << 20;  // DESIGN §6: 16 MiB per thread

  explicit CellCache(const CompressedVolume& volume, size_t capacity_bytes = kDefaultBytes);
  CellCache(const CellCache&) = delete;
  CellCache& operator=(const CellCache&) = delete;

  // Decoded values of the cell (CompressedVolume::DecodeCellValues layout); the pointer stays
  // valid until the next Get.
  const float* Get(int64_t block, int cell) {
    const uint64_t key =
        static_cast<uint64_t>(block) * kCellsPerBlock + static_cast<uint64_t>(cell);
    // The block picks a run of 64 sets (hashed), the cell its set in the run: a block's cells
    // lie side by side, as in an uncompressed volume, not scattered over the cache (with a
    // hash of the whole key a warm frame took 1.10× the uncompressed source's time, 1.05×
    // with this; docs/render.md).
    const size_t set = SetOf(static_cast<uint64_t>(block), cell);
    if (const int held = Held(key)) {
      ++hits_;
      lru_[set] = static_cast<uint8_t>(2 - held);  // the other way goes next
      return Slot(2 * set + static_cast<size_t>(held - 1));
    }
    return Miss(block, cell, key, set);
  }

  // The cell's values if the cache holds them, else null: never decodes, counts nothing.
  const float* Find(int64_t block, int cell) {
    const uint64_t key =
        static_cast<uint64_t>(block) * kCellsPerBlock + static_cast<uint64_t>(cell);
    const int held = Held(key);
    return held
               ? Slot(2 * SetOf(static_cast<uint64_t>(block), cell) + static_cast<size_t>(held - 1))
               : nullptr;
  }

  // Between frames: takes the whole budget, keeping what is held, if this frame evicted a
  // 64th of the cells it holds (its working set does not fit, or its blocks crowd some runs of
  // sets): the next frames would decode them again. Growing within the frame that found out
  // made that (fresh) frame slower than the decodes it saved.
  void GrowIfCrowded();

  uint64_t hits() const { return hits_; }
  uint64_t misses() const { return misses_; }  // = cells decoded
  void ResetCounters() { hits_ = misses_ = 0; }
  size_t capacity_cells() const { return 2 * sets_; }

 private:
  struct Way {
    uint64_t key = ~uint64_t{0};
  };
  // The run of a block: Fibonacci hashing (the upper bits of block · 2^64/φ), which spreads
  // runs of consecutive block numbers — a frame's blocks come in rows of them — evenly over
  // [0, runs_). The one-multiply mixer used before left most runs unused for small keys (the
  // head's 2016 blocks fell in 947 of 3964 runs), and a warm two-thread frame of the head
  // re-decoded ~18 k of its ~78 k cells (docs/render.md).
  size_t SetOf(uint64_t block, int cell) const {
    const uint64_t run = (((block * 0x9E3779B97F4A7C15ull) >> 32) * runs_) >> 32;
    return static_cast<size_t>(run << 6 | static_cast<uint64_t>(cell));
  }
  float* Slot(size_t way) { return values_ + way * stride_; }
  // Which way of its set holds the cell of `key`: 0 none, 1 the first, 2 the second. Two bits
  // per cell of the volume, in key order: a brick's cells are a few bytes apart, where the keys
  // of their sets lie anywhere (their loads were most of a lookup's time: docs/render.md).
  int Held(uint64_t key) const {
    return reinterpret_cast<const uint8_t*>(held_.get())[key >> 2] >> (2 * (key & 3)) & 3;
  }
  void SetHeld(uint64_t key, int held) {
    uint8_t& b = reinterpret_cast<uint8_t*>(held_.get())[key >> 2];
    const int shift = static_cast<int>(2 * (key & 3));
    b = static_cast<uint8_t>((b & ~(3 << shift)) | (held << shift));
  }
  // Allocates for `capacity_bytes`; the cells held before move into the new sets (those that
  // find no free way there go).
  void Allocate(size_t capacity_bytes);
  const float* Miss(int64_t block, int cell, uint64_t key, size_t set);

  const CompressedVolume& volume_;
  CellDecoder decoder_;
  size_t stride_;
  size_t budget_;
  uint64_t runs_ = 1, sets_ = 64;  // runs of 64 sets
  uint64_t misses_here_ = 0;       // since the last allocation
  uint64_t evictions_ = 0;         // cells replaced while below the whole budget
  bool whole_budget_ = false;      // allocated with all of budget_
  LargeBuffer<char> memory_;       // the values, then the ways, then the replacement bits
  float* values_ = nullptr;        // uninitialized: pages are touched only when used
  Way* ways_ = nullptr;
  uint8_t* lru_ = nullptr;  // per set: the way to replace next
  LargeBuffer<char> held_;  // Held() of every cell, 4 per byte
  uint64_t hits_ = 0, misses_ = 0;
};

}  // namespace zc::codec
