// Google Benchmark micro-benchmarks of the codec kernels on a procedural 12-bit volume.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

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

// Cells of every block in turn, decoded by `decode(block, cell, out)` into Out[64].
template <typename Out, typename Decode>
void DecodeCells(benchmark::State& state, Decode decode) {
  const auto& cv = File().volume();
  Out out[64];
  int64_t i = 0;
  for (auto _ : state) {
    decode(cv, i % cv.block_count(), static_cast<int>(i & 63), out);
    benchmark::DoNotOptimize(out);
    ++i;
  }
}

void BM_DecodeCell(benchmark::State& state) {
  DecodeCells<int32_t>(
      state, [](const auto& cv, int64_t b, int c, int32_t* out) { cv.DecodeCell(b, c, out); });
}
BENCHMARK(BM_DecodeCell);

// The renderer's path: a cell straight to float samples (CellCache::Miss).
void BM_DecodeCellValues(benchmark::State& state) {
  DecodeCells<float>(
      state, [](const auto& cv, int64_t b, int c, float* out) { cv.DecodeCellValues(b, c, out); });
}
BENCHMARK(BM_DecodeCellValues);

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
