#include "client/volume_flags.h"

#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::client {

void VolumeFlags::Add(CLI::App* cmd) {
  cmd->add_option("--dims", dims, "raw input: X,Y,Z voxels");
  cmd->add_option("--type", type, "raw input: u8|u16|i16|f32");
  cmd->add_option("--spacing", spacing, "raw input: SX,SY,SZ (default 1,1,1)");
  cmd->add_option("--endian", endian, "raw input: little|big (default little)");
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
  return raw;
}

}  // namespace zc::client
