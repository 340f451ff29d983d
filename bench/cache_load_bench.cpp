// How a worker opens a cached volume (issue 23, item 5): the shipped way, a private copy read
// into memory and verified by its SHA-256 (VolumeCache::Load), against the earlier one, the
// file hashed and then memory-mapped (which a file changing or shrinking underneath reaches).
// Both on the same file in the page cache, in the same run:
//   zerocast-cache-load-bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/render/volume_source.h"
#include "common/util/hash.h"
#include "worker/volume_cache.h"

namespace {

namespace fs = std::filesystem;

// A 256³ 12-bit volume, compressed at 100%, in a cache directory under its SHA-256.
struct CachedFile {
  fs::path dir = fs::temp_directory_path() / "zc_cache_load_bench";
  std::string sha, path;
  CachedFile() {
    zc::volume::Volume v;
    v.dims = {256, 256, 256};
    v.type = zc::volume::VoxelType::kU16;
    v.data.resize(v.ByteSize());
    auto* p = reinterpret_cast<uint16_t*>(v.data.data());
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0, 20);
    for (int64_t i = 0; i < v.VoxelCount(); ++i)
      p[i] = static_cast<uint16_t>(std::clamp(1000.0 + noise(rng), 0.0, 4095.0));
    zc::codec::EncodeOptions o;
    o.target = 1.0;
    fs::create_directories(dir);
    const std::string tmp = (dir / "v.tmp").string();
    zc::codec::WriteZcv(zc::codec::Encode(v, o), tmp);
    sha = zc::Sha256FileHex(tmp);
    path = (dir / (sha + ".zcv")).string();
    fs::rename(tmp, path);
  }
  ~CachedFile() { fs::remove_all(dir); }
};

const CachedFile& File() {
  static CachedFile file;
  return file;
}

void BM_LoadPrivateCopy(benchmark::State& state) {
  const CachedFile& f = File();
  for (auto _ : state) {
    zc::worker::VolumeCache cache(
        f.dir.string(), uint64_t{1} << 40, 1 << 20, [](const zc::proto::VolumeRequest&) {},
        [](const std::string&) {});
    benchmark::DoNotOptimize(cache.Load(f.sha));
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * fs::file_size(f.path)));
}
BENCHMARK(BM_LoadPrivateCopy)->Unit(benchmark::kMillisecond);

void BM_LoadHashedThenMapped(benchmark::State& state) {
  const CachedFile& f = File();
  for (auto _ : state) {
    if (zc::Sha256FileHex(f.path) != f.sha) state.SkipWithError("hash");
    auto file = zc::codec::ZcvFile::Open(f.path);
    zc::render::CompressedSource source(file->volume());
    benchmark::DoNotOptimize(source);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * fs::file_size(f.path)));
}
BENCHMARK(BM_LoadHashedThenMapped)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
