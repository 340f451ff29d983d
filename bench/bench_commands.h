// zerocast-bench subcommands.
#pragma once

#include <optional>
#include <string>

#include "common/volume/io.h"

namespace zc::bench {

struct CodecBenchArgs {
  std::string input;
  volume::RawOptions raw;
  double target = 0.07;
  bool json = false;
  bool no_zfp = false;
  int repeats = 5;
  int64_t random_fetches = 1000000;
  std::optional<double> visible_min;  // data units; default Otsu over the header histogram
};
int RunCodecBench(const CodecBenchArgs& args);

// Derives a CT-like volume from a real one (DESIGN data README): trilinear upsampling to
// `dims`, values × scale, seeded Gaussian noise, clipped to [0, clip]; written as u16 raw with
// a JSON sidecar, slice by slice.
struct MakeCtArgs {
  std::string input, output;
  std::array<int64_t, 3> dims{512, 512, 1440};
  double scale = 16.0, sigma = 20.0, clip = 4095.0;
  uint64_t seed = 1;
};
int RunMakeCt(const MakeCtArgs& args);

}  // namespace zc::bench
