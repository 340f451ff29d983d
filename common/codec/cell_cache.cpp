#include "common/codec/cell_cache.h"

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <new>

#include "common/util/memory.h"

namespace zc::codec {

CellCache::CellCache(const CompressedVolume& volume, size_t capacity_bytes)
    : volume_(volume),
      decoder_(volume),
      stride_(static_cast<size_t>(kVoxelsPerCell * volume.ValuesPerVoxel())),
      budget_(capacity_bytes),
      held_(AllocateLarge(static_cast<size_t>((volume.block_count() * kCellsPerBlock + 3) / 4),
                          /*zeroed=*/true)) {
  // Half the budget first: a frame whose cells fit never pays for the rest (its first touch
  // made fresh frames 1.16-1.21x the uncompressed source's time instead of 1.09x, docs/render.md).
  constexpr size_t kHuge = size_t{2} << 20;
  const bool halve = budget_ >= 2 * kHuge;
  Allocate(halve ? budget_ / 2 : budget_);
  whole_budget_ = !halve;
}

void CellCache::Allocate(size_t capacity_bytes) {
  // One allocation within `capacity_bytes`: a run of 64 sets of 2 ways costs 128 slots of
  // values, 128 keys and 64 replacement bytes. From 2 MiB on it is whole 2 MiB pages where the
  // kernel offers them (AllocateLarge): a frame's cells lie anywhere in the cache, with 4 KiB
  // pages a brick's cells cost a TLB miss each, and this VM's 4 KiB page faults cost ~11 µs
  // (16 MiB: 46 ms against 1 ms in huge pages).
  constexpr size_t kHuge = size_t{2} << 20;
  auto old_memory = std::move(memory_);
  const float* old_values = values_;
  const Way* old_ways = ways_;
  const size_t old_slots = old_memory ? 2 * sets_ : 0;
  const size_t run_bytes = 128 * (stride_ * sizeof(float) + sizeof(Way)) + 64;
  const size_t avail = capacity_bytes >= kHuge ? capacity_bytes / kHuge * kHuge : capacity_bytes;
  runs_ = std::max<size_t>(1, avail / run_bytes);
  sets_ = 64 * runs_;
  const size_t value_bytes = 2 * sets_ * stride_ * sizeof(float);
  const size_t bytes = value_bytes + 2 * sets_ * sizeof(Way) + sets_;
  memory_ = AllocateLarge(bytes, /*zeroed=*/false);
  values_ = reinterpret_cast<float*>(memory_.get());
  ways_ = reinterpret_cast<Way*>(memory_.get() + value_bytes);
  lru_ = reinterpret_cast<uint8_t*>(ways_ + 2 * sets_);
  std::uninitialized_fill_n(ways_, 2 * sets_, Way{});
  std::fill_n(lru_, sets_, uint8_t{0});
  for (size_t w = 0; w < old_slots; ++w) {
    const uint64_t key = old_ways[w].key;
    if (key == Way{}.key) continue;
    SetHeld(key, 0);
    const size_t set = SetOf(key / kCellsPerBlock, static_cast<int>(key % kCellsPerBlock));
    const size_t way = 2 * set + lru_[set];
    if (ways_[way].key != Way{}.key) continue;  // both ways taken
    lru_[set] ^= 1;
    ways_[way].key = key;
    SetHeld(key, static_cast<int>(way & 1) + 1);
    std::copy_n(old_values + w * stride_, stride_, Slot(way));
  }
  misses_here_ = 0;
}

void CellCache::GrowIfCrowded() {
  // A two-thread warm frame of the opaque head view: ~16 k cells per thread in the half
  // budget's 31 616, yet ~500 decodes per frame as tiles change threads; evicting a quarter of
  // the sets before growing kept it there. Growing at a 64th: 6 decodes per frame.
  if (!whole_budget_ && evictions_ > capacity_cells() / 64) {
    Allocate(budget_);
    whole_budget_ = true;
  }
  evictions_ = 0;
}

const float* CellCache::Miss(int64_t block, int cell, uint64_t key, size_t set) {
  ++misses_;
  if (!whole_budget_) {
    if (ways_[2 * set + lru_[set]].key != Way{}.key) ++evictions_;
    // Twice as many decodes as cells held: the working set does not fit. Take the whole
    // budget now (once, keeping what is held).
    if (++misses_here_ > 4 * sets_) {
      Allocate(budget_);
      whole_budget_ = true;
      set = SetOf(static_cast<uint64_t>(block), cell);
    }
  }
  const size_t way = 2 * set + lru_[set];
  lru_[set] ^= 1;
  float* out = Slot(way);
  // The slot's lines and its way's key, asked for before the decode reads the cell's record,
  // and the way's bookkeeping after it: on a volume whose frame does not fit the cache (the
  // Visible-Man size) all are cold, and the decode's first stores waited for the slot, the
  // bookkeeping for the key (0.90x and 0.98x the warm frame there; docs/render.md).
  for (size_t i = 0; i < stride_; i += 64 / sizeof(float)) __builtin_prefetch(out + i, 1);
  __builtin_prefetch(&ways_[way]);
  decoder_.DecodeCellValues(block, cell, out);  // never throws: records were checked on open
  if (ways_[way].key != Way{}.key) SetHeld(ways_[way].key, 0);
  ways_[way].key = key;
  SetHeld(key, static_cast<int>(way & 1) + 1);
  return out;
}

}  // namespace zc::codec
