#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "client/commands.h"
#include "client/volume_flags.h"
#include "common/codec/decode.h"
#include "common/codec/zcv_file.h"
#include "common/render/presets.h"
#include "common/util/check.h"
#include "common/util/strings.h"
#include "common/volume/io.h"

namespace zc::client {
namespace {

// JSON has no infinity: an exact reconstruction reports psnr_db as null.
nlohmann::json Finite(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

// The orientation keys of inspect's JSON and its text line, for a volume's affine and source.
struct OrientationReport {
  std::string letters, source, text;
  volume::Affine affine{};
};
OrientationReport ReportOrientation(bool has_orientation, const volume::Affine& orientation,
                                    volume::OrientationSource source,
                                    const std::array<double, 3>& spacing) {
  OrientationReport r;
  r.affine = has_orientation ? orientation : volume::IndexAffine(spacing);
  r.letters = volume::OrientationLetters(r.affine);
  r.source =
      volume::OrientationSourceName(has_orientation ? source : volume::OrientationSource::kNone);
  r.text = has_orientation ? r.letters + ", from " + r.source
                           : "none (index x spacing: index axes read as R, A, S)";
  return r;
}

void AddOrientation(const OrientationReport& r, nlohmann::json& j) {
  j["orientation"] = r.letters;
  j["orientation_source"] = r.source;
  std::vector<std::vector<double>> rows;
  for (int row = 0; row < 4; ++row)
    rows.push_back(
        {r.affine[static_cast<size_t>(row * 4)], r.affine[static_cast<size_t>(row * 4 + 1)],
         r.affine[static_cast<size_t>(row * 4 + 2)], r.affine[static_cast<size_t>(row * 4 + 3)]});
  j["affine"] = rows;
}

// inspect of an input volume (not a .zcv): what the reader made of it.
void InspectInput(const std::string& path, const VolumeFlags& flags, bool json) {
  const volume::Volume v = flags.Read(path);
  const volume::ValueRange range = volume::StoredRange(v);
  const OrientationReport o =
      ReportOrientation(v.has_orientation, v.orientation, v.orientation_source, v.spacing);
  nlohmann::json j;
  j["file"] = path;
  j["dims"] = {v.dims[0], v.dims[1], v.dims[2]};
  j["spacing"] = {v.spacing[0], v.spacing[1], v.spacing[2]};
  j["voxel_type"] = volume::VoxelTypeName(v.type);
  j["channels"] = v.channels;
  j["uncompressed_bytes"] = v.ByteSize();
  j["value_range"] = {range.min * v.rescale_slope + v.rescale_intercept,
                      range.max * v.rescale_slope + v.rescale_intercept};
  j["rescale"] = {v.rescale_slope, v.rescale_intercept};
  AddOrientation(o, j);
  j["notices"] = v.notices;
  if (json) {
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  std::printf("file              %s\n", path.c_str());
  std::printf("dims              %lld x %lld x %lld, %s x %d, spacing %g x %g x %g\n",
              static_cast<long long>(v.dims[0]), static_cast<long long>(v.dims[1]),
              static_cast<long long>(v.dims[2]), volume::VoxelTypeName(v.type), v.channels,
              v.spacing[0], v.spacing[1], v.spacing[2]);
  std::printf("value range       %g .. %g (data units)\n", j["value_range"][0].get<double>(),
              j["value_range"][1].get<double>());
  std::printf("orientation       %s\n", o.text.c_str());
  std::printf("affine            %s\n", volume::FormatAffine(o.affine).c_str());
}

}  // namespace

void RegisterInspect(CLI::App& app) {
  struct Args {
    std::string input, against;
    bool json = false;
    int threads = 0;
    VolumeFlags flags;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "inspect", "Describe a .zcv file (--against measures its error) or any input volume");
  cmd->add_option("FILE", args->input, ".zcv file, or any input `compress` reads")->required();
  cmd->add_option("--against", args->against,
                  "original volume to compare with (any readable input; raw flags apply to it)");
  cmd->add_flag("--json", args->json, "print one JSON object");
  cmd->add_option("--threads", args->threads, "decoder threads for --against");
  args->flags.Add(cmd);
  cmd->callback([args] {
    if (!EndsWith(ToLower(args->input), ".zcv")) {
      if (!args->against.empty()) throw Error("--against needs a .zcv FILE");
      return InspectInput(args->input, args->flags, args->json);
    }
    const auto file = codec::ZcvFile::Open(args->input);
    const codec::VolumeInfo& info = file->info();
    const auto parts = file->volume().MeasureParts();
    const double voxels = static_cast<double>(info.dims[0] * info.dims[1] * info.dims[2]);
    const double ratio =
        static_cast<double>(info.UncompressedBytes()) / static_cast<double>(file->file_size());
    nlohmann::json j;
    j["file"] = args->input;
    j["sha256"] = file->Sha256();
    j["dims"] = {info.dims[0], info.dims[1], info.dims[2]};
    j["spacing"] = {info.spacing[0], info.spacing[1], info.spacing[2]};
    j["voxel_type"] = volume::VoxelTypeName(info.voxel_type);
    j["channels"] = info.channels;
    const OrientationReport orientation = ReportOrientation(info.has_orientation, info.orientation,
                                                            info.orientation_source, info.spacing);
    AddOrientation(orientation, j);
    j["uncompressed_bytes"] = info.UncompressedBytes();
    j["compressed_bytes"] = file->file_size();
    j["ratio"] = ratio;
    j["bits_per_voxel"] = 8.0 * static_cast<double>(file->file_size()) / voxels;
    j["target"] = info.target;
    j["lossless"] = info.lossless;
    j["details_kept_fraction"] = info.details_total ? static_cast<double>(info.details_kept) /
                                                          static_cast<double>(info.details_total)
                                                    : 0.0;
    j["threshold"] = Finite(info.threshold);
    j["predictor"] = info.predictor == codec::Predictor::kLifting ? "lifting" : "none";
    if (info.requested_psnr_db > 0) j["requested_psnr_db"] = info.requested_psnr_db;
    if (info.requested_max_error > 0) j["requested_max_error"] = info.requested_max_error;
    j["value_range"] = {info.data_min, info.data_max};
    j["encoding_error"] = {{"rmse", info.rmse},
                           {"psnr_db", Finite(info.psnr_db)},
                           {"max_abs_error", info.max_abs_error}};
    const double b8 = 1.0 / 8.0;
    j["parts_bytes"] = {
        {"header_and_trailer",
         file->file_size() - parts.block_table - parts.octree - parts.payload},
        {"block_table", parts.block_table},
        {"octree", parts.octree},
        {"payload", parts.payload},
        {"payload_block_headers", static_cast<double>(parts.block_headers_bits) * b8},
        {"payload_averages", static_cast<double>(parts.averages_bits) * b8},
        {"payload_cell_headers", static_cast<double>(parts.cell_headers_bits) * b8},
        {"payload_directories", static_cast<double>(parts.directory_bits) * b8},
        {"payload_positions", static_cast<double>(parts.positions_bits) * b8},
        {"payload_codes", static_cast<double>(parts.codes_bits) * b8}};
    j["null_cell_fraction"] =
        static_cast<double>(parts.null_cells) / static_cast<double>(parts.cells);
    if (!args->against.empty()) {
      const volume::Volume original = args->flags.Read(args->against);
      const volume::Volume decoded = codec::DecodeToVolume(file->volume(), args->threads);
      const codec::ErrorStats e = codec::CompareVolumes(original, decoded);
      j["rmse"] = e.rmse;
      j["psnr_db"] = Finite(e.psnr_db);
      j["peak"] = e.peak;
      j["max_abs_error"] = e.max_abs_error;
      j["exact"] = e.exact;
      // Steps across cell faces against steps inside cells, over the foreground (the `auto`
      // preset's threshold, from the header's histogram of the original).
      const double threshold = render::ForegroundThreshold(
          {info.data_min, info.data_max, {info.histogram.begin(), info.histogram.end()}});
      const auto faces = codec::FaceRatio(original, decoded, threshold);
      j["face_ratio"] = {Finite(faces[0]), Finite(faces[1]), Finite(faces[2])};
    }
    if (args->json) {
      std::printf("%s\n", j.dump(2).c_str());
      return;
    }
    std::printf("file              %s\n", args->input.c_str());
    std::printf("sha256            %s\n", file->Sha256().c_str());
    std::printf("dims              %lld x %lld x %lld, %s x %d, spacing %g x %g x %g\n",
                static_cast<long long>(info.dims[0]), static_cast<long long>(info.dims[1]),
                static_cast<long long>(info.dims[2]), volume::VoxelTypeName(info.voxel_type),
                info.channels, info.spacing[0], info.spacing[1], info.spacing[2]);
    std::printf("value range       %g .. %g (data units)\n", info.data_min, info.data_max);
    std::printf("orientation       %s\n", orientation.text.c_str());
    std::printf("affine            %s\n", volume::FormatAffine(orientation.affine).c_str());
    std::printf(
        "size              %llu bytes of %lld uncompressed: ratio %.2f:1, %.3f bits/voxel\n",
        static_cast<unsigned long long>(file->file_size()),
        static_cast<long long>(info.UncompressedBytes()), ratio,
        8.0 * static_cast<double>(file->file_size()) / voxels);
    std::printf("target            %.4g%%%s, kept %.4g%% of %llu details\n", info.target * 100,
                info.lossless ? " (lossless)" : "", j["details_kept_fraction"].get<double>() * 100,
                static_cast<unsigned long long>(info.details_total));
    if (info.requested_psnr_db > 0)
      std::printf("chosen by         --psnr %g (the smallest target that meets it)\n",
                  info.requested_psnr_db);
    if (info.requested_max_error > 0)
      std::printf("chosen by         --max-error %g (the smallest target that meets it)\n",
                  info.requested_max_error);
    std::printf("prediction        %s\n", info.predictor == codec::Predictor::kLifting
                                              ? "lifting (details are residuals, docs/codec.md)"
                                              : "none (plain Haar)");
    std::printf("encoding error    rmse %g, psnr %s dB, max %g\n", info.rmse,
                std::isfinite(info.psnr_db) ? std::to_string(info.psnr_db).c_str() : "inf",
                info.max_abs_error);
    std::printf(
        "parts (bytes)     table %llu, octree %llu, payload %llu (averages %.0f, cell headers "
        "%.0f, "
        "positions %.0f, codes %.0f)\n",
        static_cast<unsigned long long>(parts.block_table),
        static_cast<unsigned long long>(parts.octree),
        static_cast<unsigned long long>(parts.payload),
        static_cast<double>(parts.averages_bits) * b8,
        static_cast<double>(parts.cell_headers_bits) * b8,
        static_cast<double>(parts.positions_bits) * b8, static_cast<double>(parts.codes_bits) * b8);
    if (!args->against.empty())
      std::printf(
          "against %s   rmse %g, psnr %s dB, peak %g, max abs error %g\n", args->against.c_str(),
          j["rmse"].get<double>(),
          j["psnr_db"].is_null() ? "inf" : std::to_string(j["psnr_db"].get<double>()).c_str(),
          j["peak"].get<double>(), j["max_abs_error"].get<double>());
    if (!args->against.empty()) {
      const auto& f = j["face_ratio"];
      auto num = [](const nlohmann::json& v) {
        return v.is_null() ? std::string("n/a") : std::to_string(v.get<double>()).substr(0, 5);
      };
      std::printf(
          "face ratio        %s / %s / %s (x / y / z; steps across 4-voxel cell faces "
          "over steps inside cells, foreground only; the original's ~1)\n",
          num(f[0]).c_str(), num(f[1]).c_str(), num(f[2]).c_str());
    }
  });
}

}  // namespace zc::client
