// zerocast-bench codec: the paper's Figure 1 on this machine (voxel reconstruction vs
// uncompressed access), plus ratio/PSNR per target and zfp fixed-rate at the same size.
#include <zfp.h>
#include <zfp/array3.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "bench/bench_commands.h"
#include "bench/timing.h"
#include "common/codec/decode.h"
#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/render/presets.h"
#include "common/util/check.h"
#include "common/util/strings.h"
#include "common/volume/io.h"

namespace zc::bench {
namespace {

using codec::CompressedVolume;
using volume::Volume;
using volume::VoxelType;

// Raw x-fastest array of the scalar volume, read with its own type.
struct RawArray {
  const Volume& v;
  int32_t At(int64_t index) const {
    const uint8_t* p = v.data.data();
    switch (v.type) {
      case VoxelType::kU8:
        return p[index];
      case VoxelType::kU16:
        return reinterpret_cast<const uint16_t*>(p)[index];
      case VoxelType::kI16:
        return reinterpret_cast<const int16_t*>(p)[index];
      case VoxelType::kF32:
        return static_cast<int32_t>(reinterpret_cast<const float*>(p)[index]);
    }
    return 0;
  }
};

template <typename T>
int64_t GatherCells(const T* data, const Volume& v,
                    const std::vector<std::pair<int64_t, int>>& cells,
                    const std::array<int64_t, 3>& bc) {
  int64_t sum = 0;
  int32_t buf[64];
  const auto& d = v.dims;
  for (const auto& [b, c] : cells) {
    const int64_t bx = b % bc[0], by = (b / bc[0]) % bc[1], bz = b / (bc[0] * bc[1]);
    const auto cc = codec::CellCoords(c);
    const int64_t x0 = bx * 16 + cc[0] * 4, y0 = by * 16 + cc[1] * 4, z0 = bz * 16 + cc[2] * 4;
    if (x0 + 4 <= d[0] && y0 + 4 <= d[1] && z0 + 4 <= d[2]) {  // interior: straight row copies
      for (int z = 0; z < 4; ++z)
        for (int y = 0; y < 4; ++y) {
          const T* row = data + x0 + d[0] * (y0 + y + d[1] * (z0 + z));
          for (int x = 0; x < 4; ++x) buf[x + 4 * y + 16 * z] = static_cast<int32_t>(row[x]);
        }
      DoNotOptimize(buf);
      sum += buf[(b + c) & 63];
      continue;
    }
    for (int z = 0; z < 4; ++z) {
      const int64_t k = std::min(z0 + z, d[2] - 1);
      for (int y = 0; y < 4; ++y) {
        const int64_t j = std::min(y0 + y, d[1] - 1);
        const T* row = data + d[0] * (j + d[1] * k);
        for (int x = 0; x < 4; ++x)
          buf[x + 4 * y + 16 * z] = static_cast<int32_t>(row[std::min(x0 + x, d[0] - 1)]);
      }
    }
    DoNotOptimize(buf);
    sum += buf[(b + c) & 63];
  }
  return sum;
}

int64_t GatherRaw(const Volume& v, const std::vector<std::pair<int64_t, int>>& cells,
                  const std::array<int64_t, 3>& bc) {
  switch (v.type) {
    case VoxelType::kU8:
      return GatherCells(v.data.data(), v, cells, bc);
    case VoxelType::kU16:
      return GatherCells(reinterpret_cast<const uint16_t*>(v.data.data()), v, cells, bc);
    case VoxelType::kI16:
      return GatherCells(reinterpret_cast<const int16_t*>(v.data.data()), v, cells, bc);
    case VoxelType::kF32:
      return GatherCells(reinterpret_cast<const float*>(v.data.data()), v, cells, bc);
  }
  return 0;
}

// As the renderer decodes (through a fresh CellDecoder, whose table of decoded groups lets
// neighbouring cells share their neighbourhood's work), in the given order.
int64_t DecodeCells(const CompressedVolume& cv, const std::vector<std::pair<int64_t, int>>& cells) {
  int64_t sum = 0;
  int32_t buf[3 * 64];
  codec::CellDecoder decoder(cv);
  for (const auto& [b, c] : cells) {
    decoder.DecodeCell(b, c, buf);
    DoNotOptimize(buf);
    sum += buf[(b + c) & 63];
  }
  return sum;
}

// The `auto` preset's threshold (Otsu's) over the header histogram: a default "visible" cut,
// and the foreground of the face ratio.
double OtsuThreshold(const codec::VolumeInfo& info) {
  return render::ForegroundThreshold(
      {info.data_min, info.data_max, {info.histogram.begin(), info.histogram.end()}});
}

double PsnrOf(const Volume& v, const std::vector<float>& decoded, double peak) {
  double sq = 0;
  const int64_t n = v.VoxelCount();
  for (int64_t i = 0; i < n; ++i) {
    const double e = v.DataValue(i) - (decoded[i] * v.rescale_slope + v.rescale_intercept);
    sq += e * e;
  }
  const double rmse = std::sqrt(sq / static_cast<double>(n));
  return rmse > 0 ? 20 * std::log10(peak / rmse) : INFINITY;
}

// Ratio, PSNR, face ratios and speeds per target, with zfp fixed-rate at the same whole-file
// size; `main_file` receives the file of args.target.
nlohmann::json MeasureTargets(const Volume& vol, const CodecBenchArgs& args,
                              std::unique_ptr<codec::ZcvFile>& main_file) {
  const double mb = static_cast<double>(vol.ByteSize()) / 1e6;
  std::vector<double> targets = {0.03, 0.05, 0.07, 0.10};
  if (std::find(targets.begin(), targets.end(), args.target) == targets.end())
    targets.push_back(args.target);
  nlohmann::json per_target = nlohmann::json::array();
  const double peak = [&] {
    double lo = INFINITY, hi = -INFINITY;
    for (int64_t i = 0; i < vol.VoxelCount(); ++i) {
      lo = std::min(lo, vol.DataValue(i));
      hi = std::max(hi, vol.DataValue(i));
    }
    return hi - lo;
  }();
  for (double t : targets) {
    codec::EncodeOptions o;
    o.target = t;
    codec::EncodedVolume enc;
    const double t_enc = Seconds([&] { enc = codec::Encode(vol, o); });
    auto file = codec::ZcvFile::FromBytes(codec::SerializeZcv(enc), args.input + ".zcv");
    Volume decoded;
    const double t_dec = Seconds([&] { decoded = codec::DecodeToVolume(file->volume()); });
    const codec::ErrorStats err = codec::CompareVolumes(vol, decoded);
    const auto faces = codec::FaceRatio(vol, decoded, OtsuThreshold(file->info()));
    const double bpv =
        8.0 * static_cast<double>(file->file_size()) / static_cast<double>(vol.VoxelCount());
    nlohmann::json row{
        {"target", t},
        {"compressed_bytes", file->file_size()},
        {"ratio", static_cast<double>(vol.ByteSize()) / static_cast<double>(file->file_size())},
        {"bits_per_voxel", bpv},
        {"psnr_db", err.psnr_db},
        {"rmse", err.rmse},
        {"max_abs_error", err.max_abs_error},
        {"face_ratio", {faces[0], faces[1], faces[2]}},
        {"compress_mb_per_s", mb / t_enc},
        {"decompress_mb_per_s", mb / t_dec}};
    if (!args.no_zfp) {
      // zfp fixed rate, same bits per voxel as the whole .zcv file.
      std::vector<float> f(static_cast<size_t>(vol.VoxelCount()));
      for (int64_t i = 0; i < vol.VoxelCount(); ++i) f[i] = static_cast<float>(vol.StoredValue(i));
      zfp::array3f za(static_cast<size_t>(vol.dims[0]), static_cast<size_t>(vol.dims[1]),
                      static_cast<size_t>(vol.dims[2]), bpv, f.data());
      std::vector<float> back(f.size());
      za.get(back.data());
      for (float& x : back) x = std::round(x);  // the same integer output our codec gives
      row["zfp_rate_bits_per_voxel"] = za.rate();
      row["zfp_psnr_db"] = PsnrOf(vol, back, peak);
      Volume zfp_volume = vol;
      zfp_volume.type = volume::VoxelType::kF32;
      zfp_volume.data.assign(reinterpret_cast<const uint8_t*>(back.data()),
                             reinterpret_cast<const uint8_t*>(back.data() + back.size()));
      const auto zfp_faces = codec::FaceRatio(vol, zfp_volume, OtsuThreshold(file->info()));
      row["zfp_face_ratio"] = {zfp_faces[0], zfp_faces[1], zfp_faces[2]};
    }
    std::fprintf(
        stderr,
        "target %5.1f%%: ratio %6.2f:1, %.3f bpv, PSNR %.2f dB, faces %.3f/%.3f/%.3f%s, %.0f MB/s "
        "in, %.0f MB/s out\n",
        t * 100, row["ratio"].get<double>(), bpv, err.psnr_db, faces[0], faces[1], faces[2],
        args.no_zfp ? ""
                    : (" (zfp " + std::to_string(row["zfp_psnr_db"].get<double>()) + " dB, faces " +
                       std::to_string(row["zfp_face_ratio"][0].get<double>()).substr(0, 5) + "/" +
                       std::to_string(row["zfp_face_ratio"][1].get<double>()).substr(0, 5) + "/" +
                       std::to_string(row["zfp_face_ratio"][2].get<double>()).substr(0, 5) + ")")
                          .c_str(),
        mb / t_enc, mb / t_dec);
    per_target.push_back(row);
    if (t == args.target) main_file = std::move(file);
  }
  return per_target;
}

// Pure random access, independent and as a dependent chain: the paper's Figure 1.
void MeasureRandomAccess(const Volume& vol, const CompressedVolume& cv, const CodecBenchArgs& args,
                         nlohmann::json& out) {
  const RawArray raw{vol};
  // The same 10^6 voxels for both.
  const int64_t n = args.random_fetches;
  std::vector<int64_t> xs(n), ys(n), zs(n), lin(n);
  std::mt19937_64 rng(20261213);
  for (int64_t q = 0; q < n; ++q) {
    xs[q] = static_cast<int64_t>(rng() % static_cast<uint64_t>(vol.dims[0]));
    ys[q] = static_cast<int64_t>(rng() % static_cast<uint64_t>(vol.dims[1]));
    zs[q] = static_cast<int64_t>(rng() % static_cast<uint64_t>(vol.dims[2]));
    lin[q] = vol.Index(xs[q], ys[q], zs[q]);
  }
  int64_t sum_c = 0, sum_r = 0;
  const auto [rand_c, rand_r] = CompareInterleaved(
      [&] {
        int64_t s = 0;
        for (int64_t q = 0; q < n; ++q) s += cv.DecodeVoxel(xs[q], ys[q], zs[q]);
        sum_c = s;
      },
      [&] {
        int64_t s = 0;
        for (int64_t q = 0; q < n; ++q) s += raw.At(lin[q]);
        sum_r = s;
      },
      args.repeats);
  DoNotOptimize(sum_c);
  DoNotOptimize(sum_r);
  // The same fetches as a dependent chain (each address waits for the previous value), which
  // measures latency instead of the memory-level parallelism an independent loop enjoys.
  volatile int64_t zero_source = 0;
  const int64_t zero = zero_source;
  const auto [chain_c, chain_r] = CompareInterleaved(
      [&] {
        int64_t carry = 0;
        for (int64_t q = 0; q < n; ++q)
          carry = cv.DecodeVoxel(xs[q] + (carry & zero), ys[q], zs[q]);
        sum_c = carry;
      },
      [&] {
        int64_t carry = 0;
        for (int64_t q = 0; q < n; ++q) carry = raw.At(lin[q] + (carry & zero));
        sum_r = carry;
      },
      args.repeats);
  DoNotOptimize(sum_c);
  DoNotOptimize(sum_r);

  out["random_fetches"] = n;
  out["random_access_ns_compressed"] = rand_c / static_cast<double>(n) * 1e9;
  out["random_access_ns_uncompressed"] = rand_r / static_cast<double>(n) * 1e9;
  out["random_access_ratio"] = rand_c / rand_r;
  out["random_access_dependent_ns_compressed"] = chain_c / static_cast<double>(n) * 1e9;
  out["random_access_dependent_ns_uncompressed"] = chain_r / static_cast<double>(n) * 1e9;
  out["random_access_dependent_ratio"] = chain_c / chain_r;
}

// Cell-wise: every cell in block order, then only cells a transfer function makes visible.
void MeasureCellwise(const Volume& vol, const CompressedVolume& cv, const CodecBenchArgs& args,
                     nlohmann::json& out) {
  std::vector<std::pair<int64_t, int>> all, visible;
  const double cut = args.visible_min.value_or(OtsuThreshold(cv.info()));
  const double a = cv.info().SampleScale(), b0 = cv.info().SampleOffset();
  for (int64_t b = 0; b < cv.block_count(); ++b)
    for (int c = 0; c < 64; ++c) {
      all.emplace_back(b, c);
      const auto r = cv.CellRange(b, c);
      if (std::max(r.min * a + b0, r.max * a + b0) >= cut) visible.emplace_back(b, c);
    }
  const auto bc = cv.block_counts();
  const auto [all_c, all_r] =
      CompareInterleaved([&] { DoNotOptimize(DecodeCells(cv, all)); },
                         [&] { DoNotOptimize(GatherRaw(vol, all, bc)); }, args.repeats);
  const auto [vis_c, vis_r] =
      CompareInterleaved([&] { DoNotOptimize(DecodeCells(cv, visible)); },
                         [&] { DoNotOptimize(GatherRaw(vol, visible, bc)); }, args.repeats);

  out["cells_all"] = all.size();
  out["cellwise_all_ns_per_cell_compressed"] = all_c / static_cast<double>(all.size()) * 1e9;
  out["cellwise_all_ns_per_cell_uncompressed"] = all_r / static_cast<double>(all.size()) * 1e9;
  out["cellwise_all_ratio"] = all_c / all_r;
  out["visible_min"] = cut;
  out["cells_visible"] = visible.size();
  out["cellwise_visible_ratio"] = visible.empty() ? 0.0 : vis_c / vis_r;
  out["cellwise_visible_seconds_compressed"] = vis_c;
  out["cellwise_visible_seconds_uncompressed"] = vis_r;
}

// The file's bytes by part and the share of cells with no details.
void AddParts(const CompressedVolume& cv, nlohmann::json& out) {
  const auto parts = cv.MeasureParts();
  out["parts_bytes"] = {{"block_table", parts.block_table},
                        {"octree", parts.octree},
                        {"payload", parts.payload},
                        {"payload_averages", parts.averages_bits / 8},
                        {"payload_cell_headers", parts.cell_headers_bits / 8},
                        {"payload_directories", parts.directory_bits / 8},
                        {"payload_positions", parts.positions_bits / 8},
                        {"payload_codes", parts.codes_bits / 8}};
  out["null_cell_fraction"] =
      static_cast<double>(parts.null_cells) / static_cast<double>(parts.cells);
}

void PrintSummary(const nlohmann::json& out) {
  const double all = out["cells_all"].get<double>();
  std::printf("random access   %.1f ns vs %.1f ns raw: ratio %.3f\n",
              out["random_access_ns_compressed"].get<double>(),
              out["random_access_ns_uncompressed"].get<double>(),
              out["random_access_ratio"].get<double>());
  std::printf("random, dependent chain  %.1f ns vs %.1f ns raw: ratio %.3f\n",
              out["random_access_dependent_ns_compressed"].get<double>(),
              out["random_access_dependent_ns_uncompressed"].get<double>(),
              out["random_access_dependent_ratio"].get<double>());
  std::printf("cell-wise all   %.1f ns vs %.1f ns raw per cell: ratio %.3f\n",
              out["cellwise_all_ns_per_cell_compressed"].get<double>(),
              out["cellwise_all_ns_per_cell_uncompressed"].get<double>(),
              out["cellwise_all_ratio"].get<double>());
  std::printf("cell-wise visible (%.0f of %.0f cells, value >= %g): ratio %.3f\n",
              out["cells_visible"].get<double>(), all, out["visible_min"].get<double>(),
              out["cellwise_visible_ratio"].get<double>());
}

}  // namespace

int RunCodecBench(const CodecBenchArgs& args) {
  const Volume vol = volume::ReadVolume(args.input, args.raw);
  if (vol.channels != 1) throw Error("zerocast-bench codec: scalar volumes only");
  nlohmann::json out;
  out["volume"] = args.input;
  out["dims"] = {vol.dims[0], vol.dims[1], vol.dims[2]};
  out["voxel_type"] = volume::VoxelTypeName(vol.type);
  out["uncompressed_bytes"] = vol.ByteSize();
  std::unique_ptr<codec::ZcvFile> main_file;
  out["targets"] = MeasureTargets(vol, args, main_file);
  const CompressedVolume& cv = main_file->volume();
  out["target"] = args.target;
  MeasureRandomAccess(vol, cv, args, out);
  MeasureCellwise(vol, cv, args, out);
  AddParts(cv, out);
  if (args.json)
    std::printf("%s\n", out.dump(2).c_str());
  else
    PrintSummary(out);
  return 0;
}

}  // namespace zc::bench
