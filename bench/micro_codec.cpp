// Google Benchmark micro-benchmarks of the codec kernels on a procedural 12-bit volume.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "common/codec/compressed_volume.h"
#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"

namespace {

zc::volume::Volume Procedural() {
  zc::volume::Volume v;
  v.dims = {128, 128, 128};
  v.type = zc::volume::VoxelType::kU16;
  v.data.resize(v.ByteSize());
  auto* p = reinterpret_cast<uint16_t*>(v.data.data());
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 20);
  for (int64_t k = 0; k < 128; ++k)
    for (int64_t j = 0; j < 128; ++j)
      for (int64_t i = 0; i < 128; ++i) {
        const double r = std::hypot(double(i) - 64.0, double(j) - 64.0, double(k) - 64.0);
        p[v.Index(i, j, k)] =
            static_cast<uint16_t>(std::clamp((r < 40 ? 2000.0 : 300.0) + noise(rng), 0.0, 4095.0));
      }
  return v;
}

const zc::codec::ZcvFile& File() {
  static auto f = [] {
    const auto v = Procedural();
    return zc::codec::ZcvFile::FromBytes(zc::codec::SerializeZcv(zc::codec::Encode(v)),
                                         "micro.zcv");
  }();
  return *f;
}

// Cells of every block in turn (cell index fastest), decoded by `decode(decoder, block, cell,
// out)` into Out[64] through one CellDecoder, as a renderer thread decodes neighbouring cells.
template <typename Out, typename Decode>
void DecodeCells(benchmark::State& state, Decode decode, int table_log2 = 14) {
  const auto& cv = File().volume();
  zc::codec::CellDecoder decoder(cv, table_log2);
  Out out[64];
  int64_t i = 0;
  for (auto _ : state) {
    decode(decoder, (i >> 6) % cv.block_count(), static_cast<int>(i & 63), out);
    benchmark::DoNotOptimize(out);
    ++i;
  }
  state.counters["groups_per_cell"] =
      static_cast<double>(decoder.groups_computed()) / static_cast<double>(i);
}

void BM_DecodeCell(benchmark::State& state) {
  DecodeCells<int32_t>(state,
                       [](auto& d, int64_t b, int c, int32_t* out) { d.DecodeCell(b, c, out); });
}
BENCHMARK(BM_DecodeCell);

// Cells in grid order (x fastest over the whole volume), as rays along x meet them.
void BM_DecodeCellGridOrder(benchmark::State& state) {
  const auto& cv = File().volume();
  zc::codec::CellDecoder decoder(cv);
  const auto grid = cv.cell_grid();
  int32_t out[64];
  int64_t i = 0;
  for (auto _ : state) {
    const int64_t n = i % (grid[0] * grid[1] * grid[2]);
    const int64_t x = n % grid[0], y = n / grid[0] % grid[1], z = n / grid[0] / grid[1];
    decoder.DecodeCell(cv.BlockIndex(x >> 2, y >> 2, z >> 2),
                       zc::codec::CellIndex(static_cast<int>(x & 3), static_cast<int>(y & 3),
                                            static_cast<int>(z & 3)),
                       out);
    benchmark::DoNotOptimize(out);
    ++i;
  }
  state.counters["groups_per_cell"] =
      static_cast<double>(decoder.groups_computed()) / static_cast<double>(i);
}
BENCHMARK(BM_DecodeCellGridOrder);

void BM_DecodeCellTable(benchmark::State& state) {
  DecodeCells<int32_t>(
      state, [](auto& d, int64_t b, int c, int32_t* out) { d.DecodeCell(b, c, out); },
      static_cast<int>(state.range(0)));
}
BENCHMARK(BM_DecodeCellTable)->Arg(10)->Arg(12)->Arg(16)->Arg(18);

// The renderer's path: a cell straight to float samples (CellCache::Miss).
void BM_DecodeCellValues(benchmark::State& state) {
  DecodeCells<float>(state,
                     [](auto& d, int64_t b, int c, float* out) { d.DecodeCellValues(b, c, out); });
}
BENCHMARK(BM_DecodeCellValues);

// Without a decoder's memory of its neighbours' groups (CompressedVolume::DecodeCell).
void BM_DecodeCellAlone(benchmark::State& state) {
  DecodeCells<int32_t>(state, [](auto& d, int64_t b, int c, int32_t* out) {
    (void)d;
    File().volume().DecodeCell(b, c, out);
  });
}
BENCHMARK(BM_DecodeCellAlone);

void BM_DecodeVoxel(benchmark::State& state) {
  const auto& cv = File().volume();
  std::mt19937 rng(1);
  int64_t s = 0;
  for (auto _ : state) {
    s += cv.DecodeVoxel(rng() & 127, rng() & 127, rng() & 127);
  }
  benchmark::DoNotOptimize(s);
}
BENCHMARK(BM_DecodeVoxel);

}  // namespace

BENCHMARK_MAIN();
