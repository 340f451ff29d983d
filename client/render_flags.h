// The flags of `zerocast render` (docs/design.md §8) and the one mapping from them to a job: the
// proto::JobSubmit a farm master receives. A local render turns the same job into its
// render::RenderRequest through farm::ToRenderRequest, as a worker does, so the two agree on
// every field.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "client/volume_flags.h"
#include "proto/zerocast.pb.h"

namespace zc::client {

struct RenderFlags {
  std::string volume, output, size = "512x512", tf = "auto", background = "0,0,0", tile = "16x16";
  std::string azimuth = "0";  // an angle, or a sequence's range A0:A1:STEP (sequence.h)
  double elevation = 0, zoom = 1, fov = 0, step = 0.5, ert = 0.99;
  int orbit = 0;  // a sequence of this many frames round the volume (0: one frame)
  int fps = 10;   // an animated .gif's frame rate
  bool shade = false, no_shade = false, alpha = false, stats = false, json = false, no_skip = false,
       redistribute = false;
  int threads = 0;
  double timeout = 0;              // farm only: seconds to wait for the frame (0: no limit)
  std::string view;                // a named view, instead of azimuth and elevation
  std::string master, token_file;  // a farm render when `master` is set
  VolumeFlags raw;                 // a local raw file's description

  void Add(CLI::App* cmd);
  bool farm() const { return !master.empty(); }
  bool sequence() const { return orbit > 0 || azimuth.find(':') != std::string::npos; }
  // Flags that contradict each other, or that the other kind of render cannot honour (refused
  // rather than silently ignored): zc::Error naming them.
  void CheckCombination() const;
  // The job these flags ask for, its fields checked (zc::Error naming the flag); a farm job
  // also against the farm's limits. Reads a --tf file.
  proto::JobSubmit ToJob() const;
  // The jobs of every frame: ToJob() with each frame's azimuth (one job unless sequence()).
  std::vector<proto::JobSubmit> ToJobs() const;
};

}  // namespace zc::client
