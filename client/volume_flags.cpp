#include "client/volume_flags.h"

#include <cstdio>

#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::client {

void VolumeFlags::Add(CLI::App* cmd) {
  cmd->add_option("--dims", dims, "raw input: X,Y,Z voxels");
  cmd->add_option("--type", type, "raw input: u8|u16|i16|f32");
  cmd->add_option("--spacing", spacing, "raw input: SX,SY,SZ (default 1,1,1)");
  cmd->add_option("--endian", endian, "raw input: little|big (default little)");
  cmd->add_option("--orientation", orientation,
                  "raw input or slice stack: where the index axes point, three letters such as "
                  "RAS or LPS (default: none, index axes read as R, A, S)");
  cmd->add_option("--volume-index", volume_index,
                  "4-D input (NIfTI, NRRD, MetaImage): the volume to read (default 0)");
}

volume::RawOptions VolumeFlags::ToRawOptions() const {
  volume::RawOptions raw;
  if (!dims.empty()) {
    const auto d = ParseInt3(dims, "--dims");
    raw.dims = std::array<int64_t, 3>{d[0], d[1], d[2]};
  }
  if (!type.empty()) raw.type = volume::ParseVoxelType(type);
  if (!spacing.empty()) {
    const auto s = ParseDouble3(spacing, "--spacing");
    for (double v : s)
      if (!(v > 0)) throw Error("--spacing: every value must be positive, got '" + spacing + "'");
    raw.spacing = s;
  }
  const std::string e = ToLower(endian);
  if (e != "little" && e != "big")
    throw Error("--endian: expected little or big, got '" + endian + "'");
  raw.big_endian = e == "big";
  if (!orientation.empty()) {
    volume::AffineFromLetters(orientation, {1, 1, 1}, "--orientation");  // checks the letters
    raw.orientation = orientation;
  }
  if (volume_index < 0)
    throw Error("--volume-index must be >= 0, got " + std::to_string(volume_index));
  raw.volume_index = volume_index;
  return raw;
}

volume::Volume VolumeFlags::Read(const std::string& path) const {
  volume::Volume v = volume::ReadVolume(path, ToRawOptions());
  for (const std::string& n : v.notices) std::fprintf(stderr, "note: %s\n", n.c_str());
  return v;
}

double ParseTarget(const std::string& text) {
  const std::string t = Trim(text);
  double v;
  if (!t.empty() && t.back() == '%') {
    v = ParseDouble(t.substr(0, t.size() - 1), "--target") / 100.0;
  } else {
    if (t.find_first_of(".eE") == std::string::npos) {
      throw Error("--target '" + text + "' is ambiguous: write a percentage ('" + t +
                  "%') or a fraction with a decimal point ('0.07' is 7%)");
    }
    v = ParseDouble(t, "--target");
  }
  if (!(v > 0.0 && v <= 1.0))
    throw Error("--target '" + text + "' must lie in (0%, 100%] (a fraction in (0, 1])");
  return v;
}

}  // namespace zc::client
