// What a local or a farm render hands to the output stage (client/render.cpp).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/render/frame_renderer.h"
#include "common/volume/orientation.h"
#include "proto/zerocast.pb.h"

namespace zc::client {

struct Rendered {
  render::Frame frame;
  double seconds = 0;
  std::string volume_sha256;
  std::string tf_json;                      // the transfer function, for the image's metadata
  std::vector<proto::WorkerTiles> workers;  // farm only
  double master_seconds = 0;                // farm only: the master's job start → last tile
  uint32_t background_tiles = 0;            // farm only: tiles the master filled itself
  proto::FrameResult totals;                // farm only: the master's totals (no pixels)
  std::optional<volume::Affine> affine;     // the volume's index → world affine
  std::string orientation_source = "none";  // where it came from (orientation.h names)
};

}  // namespace zc::client
