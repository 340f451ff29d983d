// The measured inputs of zerocast-bench simulate: what one tile of a frame costs on this
// machine (rendered for real), what the master and the worker spend per message, and the
// costs file that replays them (--save-costs / --load-costs).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "bench/bench_commands.h"
#include "common/render/frame_renderer.h"

namespace zc::bench {

// Measured inputs of one (frame, tile size) configuration.
struct TileCosts {
  int tile = 0;
  std::vector<render::TileRect> rects;
  std::vector<double> seconds;      // render time of each tile on one thread of this machine
  std::vector<uint8_t> background;  // tiles the master fills itself (as zerocast-master does)
  double setup_seconds = 0;         // Scene construction per job per worker (as simulated)
  double cold_setup_seconds = 0, warm_setup_seconds = 0;  // without / with a reusable visibility
  int channels = 3;
  double master_decode_seconds = 0, master_encode_seconds = 0, worker_pack_seconds = 0;
  double master_submit_seconds = 0;         // the master's job set-up at submit (tiles, background)
  double per_pixel_background_seconds = 0;  // the background test without culling, for reference
  size_t result_bytes = 0;
  // An assignment message on the wire (protocol 6, from real encodings, never from a costs
  // file): its frame without tiles, each tile, and what the job's first tile on a connection
  // adds (the volume's identity and the job's parameters).
  size_t batch_bytes = 0, tile_bytes = 0, first_tile_extra_bytes = 0;
};

// Measured costs of every tile size of `a`: replayed from --load-costs, or measured (and
// written to --save-costs).
std::vector<TileCosts> Costs(const SimulateArgs& a);

}  // namespace zc::bench
