// Headerless raw volumes: voxels x fastest, described by RawOptions (the `--dims --type
// --spacing --endian` flags) or by a JSON sidecar beside the file:
//   {"dims": [x, y, z], "type": "u16", "spacing": [sx, sy, sz], "endian": "little",
//    "channels": 1, "rescale_slope": 1, "rescale_intercept": 0, "orientation": [16 numbers]}
// (dims and type required). The sidecar is PATH.json, or PATH with its extension replaced by
// .json. Flags win: when --dims or --type is given the sidecar is not read; --spacing and
// --endian big also override a sidecar's values.
#pragma once

#include <optional>
#include <string>

#include "common/volume/io.h"
#include "common/volume/volume.h"

namespace zc::volume {

// The file size must equal dims × bytes per voxel exactly.
Volume ReadRaw(const std::string& path, const RawOptions& options = {});

// The sidecar ReadRaw would use for `path`, if one exists.
std::optional<std::string> FindRawSidecar(const std::string& path);

// Writes little-endian voxels of the volume's own type and the sidecar PATH.json.
void WriteRaw(const Volume& v, const std::string& path);

}  // namespace zc::volume
