#include "common/codec/cell_cache.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <utility>
#include <vector>

#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "tests/support/test_volumes.h"

namespace zc::codec {
namespace {

using volume::VoxelType;

std::unique_ptr<ZcvFile> Compressed(const volume::Volume& v, double target) {
  EncodeOptions o;
  o.target = target;
  return ZcvFile::FromBytes(SerializeZcv(Encode(v, o)), "test.zcv");
}

bool SameAsDecoded(const CompressedVolume& v, int64_t block, int cell, const float* got) {
  std::vector<float> want(static_cast<size_t>(kVoxelsPerCell * v.ValuesPerVoxel()));
  v.DecodeCellValues(block, cell, want.data());
  return std::memcmp(want.data(), got, want.size() * sizeof(float)) == 0;
}

// Whatever the order and however often cells are evicted, Get gives the cell's own decoded
// values; every lookup is a hit or a decode.
TEST(CellCache, GivesEachCellsDecodedValuesUnderEviction) {
  const auto file = Compressed(test::Phantom({40, 36, 33}, VoxelType::kU16, 4000), 0.07);
  const CompressedVolume& v = file->volume();
  const int64_t cells = v.block_count() * kCellsPerBlock;
  for (const size_t budget : {size_t{1}, size_t{20000}, size_t{16} << 20}) {
    CellCache cache(v, budget);
    ASSERT_GE(cache.capacity_cells(), 2u);
    std::mt19937 rng(3);
    int wrong = 0;
    const int lookups = 20000;
    for (int i = 0; i < lookups; ++i) {
      const int64_t key = static_cast<int64_t>(rng() % static_cast<uint64_t>(cells));
      const int64_t block = key / kCellsPerBlock;
      const int cell = static_cast<int>(key % kCellsPerBlock);
      wrong += !SameAsDecoded(v, block, cell, cache.Get(block, cell));
    }
    EXPECT_EQ(wrong, 0) << "budget " << budget;
    EXPECT_EQ(cache.hits() + cache.misses(), static_cast<uint64_t>(lookups));
    if (cache.capacity_cells() >= static_cast<size_t>(cells))
      EXPECT_LE(cache.misses(), static_cast<uint64_t>(cells)) << "a cache that holds them all";
    else
      EXPECT_GT(cache.misses(), static_cast<uint64_t>(cache.capacity_cells()));
  }
}

// Find answers from the cache only: null for a cell never asked for (nothing decoded), the
// very values Get gave for one it holds, and no counter moves.
TEST(CellCache, FindNeverDecodes) {
  const auto file = Compressed(test::Phantom({40, 36, 33}, VoxelType::kU16, 4000), 0.07);
  const CompressedVolume& v = file->volume();
  CellCache cache(v);
  EXPECT_EQ(cache.Find(0, 5), nullptr);
  const float* got = cache.Get(0, 5);
  EXPECT_EQ(cache.Find(0, 5), got);
  EXPECT_TRUE(SameAsDecoded(v, 0, 5, cache.Find(0, 5)));
  EXPECT_EQ(cache.Find(0, 6), nullptr);
  EXPECT_EQ(cache.Find(1, 5), nullptr);
  EXPECT_EQ(cache.misses(), 1u);
  EXPECT_EQ(cache.hits(), 0u);
}

// Which cells the cache holds is kept beside its sets (two bits per cell of the volume): under
// eviction and growth, Find gives a cell's decoded values wherever it gives anything, the slot
// Get just gave, and nothing for cells it let go.
TEST(CellCache, FindAgreesWithWhatItHoldsUnderEvictionAndGrowth) {
  const auto file = Compressed(test::Phantom({40, 36, 33}, VoxelType::kU16, 4000), 0.07);
  const CompressedVolume& v = file->volume();
  const int64_t cells = v.block_count() * kCellsPerBlock;
  for (const size_t budget : {size_t{20000}, size_t{6} << 20}) {
    CellCache cache(v, budget);
    std::mt19937 rng(5);
    int wrong = 0, found = 0, gone = 0;
    for (int i = 0; i < 30000; ++i) {
      if (i % 5000 == 4999) cache.GrowIfCrowded();  // between "frames"
      const int64_t key = static_cast<int64_t>(rng() % static_cast<uint64_t>(cells));
      const float* got = cache.Get(key / kCellsPerBlock, static_cast<int>(key % kCellsPerBlock));
      wrong += cache.Find(key / kCellsPerBlock, static_cast<int>(key % kCellsPerBlock)) != got;
      const int64_t other = static_cast<int64_t>(rng() % static_cast<uint64_t>(cells));
      const float* held =
          cache.Find(other / kCellsPerBlock, static_cast<int>(other % kCellsPerBlock));
      if (held) {
        ++found;
        wrong += !SameAsDecoded(v, other / kCellsPerBlock, static_cast<int>(other % kCellsPerBlock),
                                held);
      } else {
        ++gone;
      }
    }
    EXPECT_EQ(wrong, 0) << "budget " << budget;
    EXPECT_GT(found, 1000) << "budget " << budget;
    EXPECT_GT(gone, 1000) << "budget " << budget;
  }
}

// The cache stays within its budget, and two blocks' cells (each set has two ways, so they fit
// wherever the blocks hash) are decoded once: the second pass only hits.
TEST(CellCache, StaysWithinItsBudgetAndKeepsASmallWorkingSet) {
  const auto file = Compressed(test::Phantom({64, 64, 64}, VoxelType::kU16, 4000), 0.07);
  const CompressedVolume& v = file->volume();
  const size_t budget = size_t{1} << 20;
  CellCache cache(v, budget);
  const size_t per_cell = kVoxelsPerCell * sizeof(float);
  EXPECT_LE(cache.capacity_cells() * per_cell, budget);
  EXPECT_GE(cache.capacity_cells() * per_cell * 4, budget) << "uses at least a quarter of it";
  for (int pass = 0; pass < 2; ++pass)
    for (int64_t block = 0; block < 2; ++block)
      for (int cell = 0; cell < kCellsPerBlock; ++cell) cache.Get(block, cell);
  EXPECT_EQ(cache.misses(), 2u * kCellsPerBlock);
  EXPECT_EQ(cache.hits(), 2u * kCellsPerBlock);
  cache.ResetCounters();
  EXPECT_EQ(cache.hits() + cache.misses(), 0u);
}

// A working set larger than the first half of the budget: the cache takes the whole budget once
// it has decoded twice what it holds, and then keeps most of the set.
TEST(CellCache, TakesItsWholeBudgetForAWorkingSetThatDoesNotFitTheHalf) {
  const auto file = Compressed(test::Phantom({128, 128, 96}, VoxelType::kU16, 4000), 0.07);
  const CompressedVolume& v = file->volume();
  const size_t budget = size_t{8} << 20;
  CellCache cache(v, budget);
  const size_t first = cache.capacity_cells();
  const size_t per_cell = kVoxelsPerCell * sizeof(float);
  EXPECT_LE(first * per_cell, budget / 2);
  const int64_t working = static_cast<int64_t>(first) * 5 / 4;  // 1.25 × the first capacity
  ASSERT_LE(working, v.block_count() * kCellsPerBlock);
  std::vector<uint64_t> misses;
  for (int pass = 0; pass < 4; ++pass) {
    const uint64_t before = cache.misses();
    for (int64_t c = 0; c < working; ++c) {
      const float* got = cache.Get(c / kCellsPerBlock, static_cast<int>(c % kCellsPerBlock));
      if (c % 997 == 0) {
        EXPECT_TRUE(
            SameAsDecoded(v, c / kCellsPerBlock, static_cast<int>(c % kCellsPerBlock), got));
      }
    }
    misses.push_back(cache.misses() - before);
  }
  EXPECT_GT(cache.capacity_cells(), first * 3 / 2);
  EXPECT_LE(cache.capacity_cells() * per_cell, budget);
  EXPECT_EQ(misses[0], static_cast<uint64_t>(working));
  EXPECT_LT(misses[3] * 5, static_cast<uint64_t>(working)) << "the grown cache keeps most of it";
}

// Cell 0 of the first n blocks, n the fewest whose blocks crowd a run of sets (three in its two
// ways, which thrash): far fewer cells than the half budget holds. The passes of one frame do
// not make the cache grow; GrowIfCrowded (between frames) does once a 64th of the cells held
// were evicted, not before, and the same passes then miss less. A cache that evicted nothing
// stays as it is.
TEST(CellCache, GrowsBetweenFramesWhenItsBlocksCrowdIt) {
  const auto file = Compressed(test::Phantom({128, 128, 96}, VoxelType::kU16, 4000), 0.07);
  const CompressedVolume& v = file->volume();
  const size_t budget = size_t{8} << 20;
  const auto pass = [](CellCache& cache, int64_t n) {
    const uint64_t before = cache.misses();
    for (int64_t b = 0; b < n; ++b) cache.Get(b, 0);
    return cache.misses() - before;
  };
  int64_t n = 0;
  uint64_t crowded = 0;
  while (crowded == 0 && n < v.block_count()) {
    CellCache probe(v, budget);
    pass(probe, ++n);
    crowded = pass(probe, n);
  }
  ASSERT_GT(crowded, 0u) << "no run of sets crowded: the test needs another volume";
  CellCache cache(v, budget);
  const size_t first = cache.capacity_cells();
  ASSERT_LT(static_cast<size_t>(n) * 4, first);
  pass(cache, n);
  ASSERT_EQ(pass(cache, n), crowded);
  ASSERT_LT(2 * crowded, first / 64);
  cache.GrowIfCrowded();
  EXPECT_EQ(cache.capacity_cells(), first) << "grew before a 64th of it was evicted";
  // Enough passes to evict a 64th of the cells held (a miss here evicts), far fewer misses
  // than the twice-its-size that makes it grow within a frame.
  const uint64_t passes = first / 64 / crowded + 2;
  ASSERT_LT(passes * crowded, 2 * first);
  for (uint64_t i = 0; i < passes; ++i) pass(cache, n);
  EXPECT_EQ(cache.capacity_cells(), first) << "grew within a frame";
  cache.GrowIfCrowded();
  EXPECT_GT(cache.capacity_cells(), first * 3 / 2);
  EXPECT_LT(pass(cache, n), crowded);

  CellCache quiet(v, budget);
  for (int64_t b = 0; b < 8; ++b) quiet.Get(b, 0);
  quiet.GrowIfCrowded();
  EXPECT_EQ(quiet.capacity_cells(), first);
}

// A frame's blocks come in rows of consecutive numbers. Every second block of a head-sized grid
// (12 × 14 × 12 blocks) in a 64 MiB cache, every eighth in a 16 MiB one: far fewer cells than
// the first half of the budget holds, and the second pass only hits. (The mixer used before put
// the 1008 blocks in 260 of the 991 runs of sets, the 252 in 52 of 247: at 64 MiB, 58 176 of the
// 64 512 cells missed in the second pass.)
TEST(CellCache, SpreadsRowsOfBlocksOverItsSets) {
  const auto file = Compressed(
      test::MakeVolume({192, 224, 192}, VoxelType::kU16,
                       [](int64_t i, int64_t j, int64_t k, int) { return (i + j + k) % 7; }),
      0.07);
  const CompressedVolume& v = file->volume();
  ASSERT_EQ(v.block_count(), 2016);
  for (const auto& [mib, stride] : {std::pair{size_t{64}, 2}, std::pair{size_t{16}, 8}}) {
    CellCache cache(v, mib << 20);
    const auto cells =
        static_cast<uint64_t>((v.block_count() + stride - 1) / stride * kCellsPerBlock);
    ASSERT_LE(cells, cache.capacity_cells());
    for (int pass = 0; pass < 2; ++pass) {
      cache.ResetCounters();
      for (int64_t b = 0; b < v.block_count(); b += stride)
        for (int cell = 0; cell < kCellsPerBlock; ++cell) cache.Get(b, cell);
    }
    EXPECT_EQ(cache.misses(), 0u) << mib << " MiB, every " << stride << " blocks";
    EXPECT_EQ(cache.hits(), cells);
  }
}

// Growing keeps what the cache held where the bigger cache has a way free for it (blocks that
// crowd a run of sets lose some cells): most of the cells asked for just before it grew are
// hits after, with their values. (Before, growing dropped everything.)
TEST(CellCache, GrowingKeepsTheCellsItHeld) {
  const auto file = Compressed(test::Phantom({128, 128, 96}, VoxelType::kU16, 4000), 0.07);
  const CompressedVolume& v = file->volume();
  CellCache cache(v, size_t{8} << 20);
  const size_t first = cache.capacity_cells();
  const int64_t cells = v.block_count() * kCellsPerBlock;
  int64_t grew_at = -1;
  for (int64_t i = 0; i < 4 * cells && grew_at < 0; ++i) {
    const int64_t c = i % cells;
    cache.Get(c / kCellsPerBlock, static_cast<int>(c % kCellsPerBlock));
    if (cache.capacity_cells() > first) grew_at = c;
  }
  ASSERT_GT(grew_at, 200) << "the cache never grew";
  const uint64_t misses = cache.misses();
  int wrong = 0;
  for (int64_t c = grew_at - 200; c < grew_at; ++c) {
    const int64_t block = c / kCellsPerBlock;
    const int cell = static_cast<int>(c % kCellsPerBlock);
    wrong += !SameAsDecoded(v, block, cell, cache.Get(block, cell));
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_LT(cache.misses() - misses, 200u / 2) << "most cells held before growing went";
}

}  // namespace
}  // namespace zc::codec
