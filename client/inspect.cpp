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
#include "common/util/human_units.h"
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
  std::printf("dims              %lld x %lld x %lld, %s x %d, spacing %s x %s x %s\n",
              static_cast<long long>(v.dims[0]), static_cast<long long>(v.dims[1]),
              static_cast<long long>(v.dims[2]), volume::VoxelTypeName(v.type), v.channels,
              FormatNumber(v.spacing[0]).c_str(), FormatNumber(v.spacing[1]).c_str(),
              FormatNumber(v.spacing[2]).c_str());
  std::printf("size              %s uncompressed\n",
              FormatBytes(static_cast<double>(v.ByteSize())).c_str());
  std::printf("value range       %s .. %s (data units)\n",
              FormatNumber(j["value_range"][0].get<double>()).c_str(),
              FormatNumber(j["value_range"][1].get<double>()).c_str());
  std::printf("orientation       %s\n", o.text.c_str());
  std::printf("affine            %s\n", volume::FormatAffine(o.affine).c_str());
}

struct InspectArgs {
  std::string input, against;
  bool json = false;
  int threads = 0;
  VolumeFlags flags;
};

// inspect of a .zcv: its header, the bytes of its parts and, with --against, its error.
nlohmann::json DescribeZcv(const codec::ZcvFile& file, const InspectArgs& args) {
  const codec::VolumeInfo& info = file.info();
  const auto parts = file.volume().MeasureParts();
  const double voxels = static_cast<double>(info.dims[0] * info.dims[1] * info.dims[2]);
  nlohmann::json j;
  j["file"] = args.input;
  j["sha256"] = file.Sha256();
  j["dims"] = {info.dims[0], info.dims[1], info.dims[2]};
  j["spacing"] = {info.spacing[0], info.spacing[1], info.spacing[2]};
  j["voxel_type"] = volume::VoxelTypeName(info.voxel_type);
  j["channels"] = info.channels;
  AddOrientation(ReportOrientation(info.has_orientation, info.orientation, info.orientation_source,
                                   info.spacing),
                 j);
  j["uncompressed_bytes"] = info.UncompressedBytes();
  j["compressed_bytes"] = file.file_size();
  j["ratio"] =
      static_cast<double>(info.UncompressedBytes()) / static_cast<double>(file.file_size());
  j["bits_per_voxel"] = 8.0 * static_cast<double>(file.file_size()) / voxels;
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
      {"header_and_trailer", file.file_size() - parts.block_table - parts.octree - parts.payload},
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
  if (args.against.empty()) return j;
  const volume::Volume original = args.flags.Read(args.against);
  const volume::Volume decoded = codec::DecodeToVolume(file.volume(), args.threads);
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
  return j;
}

// A number of the JSON for people (at most 4 significant digits); "inf" for null (exact).
std::string Num(const nlohmann::json& v) {
  return v.is_null() ? std::string("inf") : FormatNumber(v.get<double>());
}

void PrintZcv(const nlohmann::json& j, const codec::VolumeInfo& info, const std::string& against) {
  const auto& d = j["dims"];
  const auto& sp = j["spacing"];
  std::printf("file              %s\n", j["file"].get<std::string>().c_str());
  std::printf("sha256            %s\n", j["sha256"].get<std::string>().c_str());
  std::printf("dims              %lld x %lld x %lld, %s x %d, spacing %s x %s x %s\n",
              d[0].get<long long>(), d[1].get<long long>(), d[2].get<long long>(),
              volume::VoxelTypeName(info.voxel_type), info.channels, Num(sp[0]).c_str(),
              Num(sp[1]).c_str(), Num(sp[2]).c_str());
  std::printf("value range       %s .. %s (data units)\n", Num(info.data_min).c_str(),
              Num(info.data_max).c_str());
  const OrientationReport orientation = ReportOrientation(info.has_orientation, info.orientation,
                                                          info.orientation_source, info.spacing);
  std::printf("orientation       %s\n", orientation.text.c_str());
  std::printf("affine            %s\n", volume::FormatAffine(orientation.affine).c_str());
  std::printf("size              %s of %s uncompressed: ratio %s:1, %s bits/voxel\n",
              FormatBytes(j["compressed_bytes"].get<double>()).c_str(),
              FormatBytes(j["uncompressed_bytes"].get<double>()).c_str(), Num(j["ratio"]).c_str(),
              Num(j["bits_per_voxel"]).c_str());
  std::printf("target            %s%s, kept %s of %s details\n", FormatPercent(info.target).c_str(),
              info.lossless ? " (lossless)" : "",
              FormatPercent(j["details_kept_fraction"].get<double>()).c_str(),
              FormatSi(static_cast<double>(info.details_total)).c_str());
  if (info.requested_psnr_db > 0)
    std::printf("chosen by         --psnr %s (the smallest target that meets it)\n",
                FormatNumber(info.requested_psnr_db).c_str());
  if (info.requested_max_error > 0)
    std::printf("chosen by         --max-error %s (the smallest target that meets it)\n",
                FormatNumber(info.requested_max_error).c_str());
  std::printf("prediction        %s\n", info.predictor == codec::Predictor::kLifting
                                            ? "lifting (details are residuals, docs/codec.md)"
                                            : "none (plain Haar)");
  const auto& enc = j["encoding_error"];
  std::printf("encoding error    rmse %s, psnr %s dB, max %s\n", Num(enc["rmse"]).c_str(),
              Num(enc["psnr_db"]).c_str(), Num(enc["max_abs_error"]).c_str());
  const auto& p = j["parts_bytes"];
  const auto bytes = [&p](const char* key) { return FormatBytes(p[key].get<double>()); };
  std::printf("parts             table %s, octree %s, payload %s\n", bytes("block_table").c_str(),
              bytes("octree").c_str(), bytes("payload").c_str());
  std::printf("payload           averages %s, cell headers %s, positions %s, codes %s\n",
              bytes("payload_averages").c_str(), bytes("payload_cell_headers").c_str(),
              bytes("payload_positions").c_str(), bytes("payload_codes").c_str());
  if (!j.contains("rmse")) return;
  std::printf("against %s   rmse %s, psnr %s dB, peak %s, max abs error %s\n", against.c_str(),
              Num(j["rmse"]).c_str(), Num(j["psnr_db"]).c_str(), Num(j["peak"]).c_str(),
              Num(j["max_abs_error"]).c_str());
  const auto& f = j["face_ratio"];
  std::printf(
      "face ratio        %s / %s / %s (x / y / z: steps across cell faces over steps inside, "
      "foreground; original ~1)\n",
      f[0].is_null() ? "n/a" : Num(f[0]).c_str(), f[1].is_null() ? "n/a" : Num(f[1]).c_str(),
      f[2].is_null() ? "n/a" : Num(f[2]).c_str());
}

}  // namespace

void RegisterInspect(CLI::App& app) {
  auto args = std::make_shared<InspectArgs>();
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
    const nlohmann::json j = DescribeZcv(*file, *args);
    if (args->json)
      std::printf("%s\n", j.dump(2).c_str());
    else
      PrintZcv(j, file->info(), args->against);
  });
}

}  // namespace zc::client
