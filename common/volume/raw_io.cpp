#include "common/volume/raw_io.h"

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "common/util/check.h"
#include "common/util/file.h"
#include "common/volume/byte_stream.h"
#include "common/volume/samples.h"

namespace zc::volume {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct RawLayout {
  std::array<int64_t, 3> dims{};
  VoxelType type = VoxelType::kU8;
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  bool big_endian = false;
  int channels = 1;
  double rescale_slope = 1.0, rescale_intercept = 0.0;
  bool has_orientation = false;
  std::array<double, 16> orientation{};
};

void CheckSpacing(const std::array<double, 3>& s, const std::string& where) {
  for (double x : s) {
    if (!(std::isfinite(x) && x > 0.0))
      throw Error(where + ": spacing values must be positive and finite, got " + std::to_string(x));
  }
}

double JsonNumber(const json& j, const char* key, const std::string& where) {
  if (!j.is_number()) throw Error(where + ": \"" + key + "\" must be a number, got " + j.dump());
  const double x = j.get<double>();
  if (!std::isfinite(x)) throw Error(where + ": \"" + key + "\" must be finite");
  return x;
}

RawLayout ParseSidecar(const std::string& sidecar) {
  const std::string where = "raw sidecar '" + sidecar + "'";
  const json j = json::parse(ReadFileText(sidecar), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw Error(where + ": not valid JSON");
  if (!j.is_object()) throw Error(where + ": expected a JSON object");
  RawLayout l;

  if (!j.contains("dims")) throw Error(where + ": missing \"dims\": [x, y, z]");
  const json& dims = j["dims"];
  if (!dims.is_array() || dims.size() != 3)
    throw Error(where + ": \"dims\" must be [x, y, z], got " + dims.dump());
  for (int a = 0; a < 3; ++a) {
    if (!dims[a].is_number_integer() || dims[a].get<int64_t>() <= 0)
      throw Error(where + ": \"dims\" must hold positive integers, got " + dims.dump());
    l.dims[a] = dims[a].get<int64_t>();
  }

  if (!j.contains("type")) throw Error(where + ": missing \"type\" (u8, u16, i16 or f32)");
  if (!j["type"].is_string()) throw Error(where + ": \"type\" must be a string");
  try {
    l.type = ParseVoxelType(j["type"].get<std::string>());
  } catch (const Error& e) {
    throw Error(where + ": \"type\": " + e.what());
  }

  if (j.contains("spacing")) {
    const json& s = j["spacing"];
    if (!s.is_array() || s.size() != 3)
      throw Error(where + ": \"spacing\" must be [sx, sy, sz], got " + s.dump());
    for (int a = 0; a < 3; ++a) l.spacing[a] = JsonNumber(s[a], "spacing", where);
    CheckSpacing(l.spacing, where);
  }
  if (j.contains("endian")) {
    const json& e = j["endian"];
    if (e == "little") {
      l.big_endian = false;
    } else if (e == "big") {
      l.big_endian = true;
    } else {
      throw Error(where + ": \"endian\" must be \"little\" or \"big\", got " + e.dump());
    }
  }
  if (j.contains("channels")) {
    const json& c = j["channels"];
    if (!c.is_number_integer() || (c.get<int>() != 1 && c.get<int>() != 3))
      throw Error(where + ": \"channels\" must be 1 or 3, got " + c.dump());
    l.channels = c.get<int>();
  }
  if (j.contains("rescale_slope"))
    l.rescale_slope = JsonNumber(j["rescale_slope"], "rescale_slope", where);
  if (j.contains("rescale_intercept"))
    l.rescale_intercept = JsonNumber(j["rescale_intercept"], "rescale_intercept", where);
  if (l.rescale_slope == 0.0) throw Error(where + ": \"rescale_slope\" must not be 0");
  if (j.contains("orientation")) {
    const json& o = j["orientation"];
    if (!o.is_array() || o.size() != 16)
      throw Error(where + ": \"orientation\" must be 16 numbers (row-major 4x4)");
    for (size_t i = 0; i < 16; ++i) l.orientation[i] = JsonNumber(o[i], "orientation", where);
    l.has_orientation = true;
  }
  return l;
}

RawLayout LayoutFor(const std::string& path, const RawOptions& options) {
  if (options.dims || options.type) {
    if (!options.dims)
      throw Error("raw volume '" + path + "': --dims X,Y,Z is required with --type");
    if (!options.type)
      throw Error("raw volume '" + path + "': --type u8|u16|i16|f32 is required with --dims");
    RawLayout l;
    l.dims = *options.dims;
    l.type = *options.type;
    if (options.spacing) l.spacing = *options.spacing;
    l.big_endian = options.big_endian;
    l.channels = options.channels;
    return l;
  }
  const auto sidecar = FindRawSidecar(path);
  if (!sidecar)
    throw Error("raw volume '" + path +
                "' needs --dims X,Y,Z and --type u8|u16|i16|f32 (or a JSON sidecar '" + path +
                ".json')");
  RawLayout l = ParseSidecar(*sidecar);
  if (options.spacing) l.spacing = *options.spacing;
  if (options.big_endian) l.big_endian = true;
  return l;
}

}  // namespace

std::optional<std::string> FindRawSidecar(const std::string& path) {
  std::error_code ec;
  const std::string appended = path + ".json";
  if (fs::is_regular_file(appended, ec)) return appended;
  fs::path replaced(path);
  replaced.replace_extension(".json");
  if (replaced.string() != path && fs::is_regular_file(replaced, ec)) return replaced.string();
  return std::nullopt;
}

Volume ReadRaw(const std::string& path, const RawOptions& options) {
  const uint64_t file_bytes = FileSize(path);  // a missing file is the first thing to report
  const RawLayout l = LayoutFor(path, options);
  const std::string where = "raw volume '" + path + "'";
  CheckSpacing(l.spacing, where);
  if (l.channels != 1 && l.channels != 3)
    throw Error(where + ": channels must be 1 or 3, got " + std::to_string(l.channels));
  if (l.channels == 3 && l.type != VoxelType::kU8)
    throw Error(where + ": RGB (3 channels) needs type u8, not " + VoxelTypeName(l.type));

  Volume v;
  v.source = path;
  v.dims = l.dims;
  v.type = l.type;
  v.channels = l.channels;
  CheckDims(v.dims, v.BytesPerVoxel(), path);
  const uint64_t expected = v.ByteSize();
  const std::string layout =
      FormatDims(v.dims) + " " + VoxelTypeName(v.type) + (v.channels == 3 ? " RGB" : "");
  if (file_bytes < expected)
    throw Error(where + " is truncated: expected " + std::to_string(expected) + " bytes (" +
                layout + "), file has " + std::to_string(file_bytes) + " bytes");
  if (file_bytes > expected)
    throw Error(where + " has " + std::to_string(file_bytes) + " bytes, but " + layout +
                " needs exactly " + std::to_string(expected) + " (check --dims and --type)");

  StoreSamples(ReadFileRange(path, 0, expected, "voxel data"), SampleTypeOf(l.type), l.big_endian,
               v);
  v.spacing = l.spacing;
  v.rescale_slope = l.rescale_slope;
  v.rescale_intercept = l.rescale_intercept;
  if (l.has_orientation) {
    SetOrientation(v, l.orientation, OrientationSource::kSidecar);
  }
  CheckFinite(v);
  return v;
}

void WriteRaw(const Volume& v, const std::string& path) {
  CheckConsistent(v);
  AtomicOutputFile out(path);
  WriteSamplesLittleEndian(v, out);
  out.Commit();

  json side = {{"dims", v.dims},
               {"type", VoxelTypeName(v.type)},
               {"spacing", v.spacing},
               {"endian", "little"},
               {"channels", v.channels}};
  if (v.rescale_slope != 1.0 || v.rescale_intercept != 0.0) {
    side["rescale_slope"] = v.rescale_slope;
    side["rescale_intercept"] = v.rescale_intercept;
  }
  if (v.has_orientation) side["orientation"] = v.orientation;
  const std::string text = side.dump(2) + "\n";
  WriteFileAtomic(path + ".json", {reinterpret_cast<const uint8_t*>(text.data()), text.size()});
}

}  // namespace zc::volume
