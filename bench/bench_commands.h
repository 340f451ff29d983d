// zerocast-bench subcommands.
#pragma once

#include <optional>
#include <string>
#include <vector>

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

// Derives a CT-like volume from a real one (the CT-like volume of docs/codec.md): trilinear
// upsampling to `dims`, values × scale, seeded Gaussian noise, clipped to [0, clip]; written as u16
// raw with a JSON sidecar, slice by slice.
struct MakeCtArgs {
  std::string input, output;
  std::array<int64_t, 3> dims{512, 512, 1440};
  double scale = 16.0, sigma = 20.0, clip = 4095.0;
  uint64_t seed = 1;
};
int RunMakeCt(const MakeCtArgs& args);

struct RenderBenchArgs {
  std::string input;
  volume::RawOptions raw;
  double target = 0.07, step = 0.5, azimuth = 0, elevation = 0;
  int width = 512, height = 512, threads = 2, repeats = 3, tile = 16;
  size_t cell_cache_mib = 16;  // each render thread's decoded-cell cache
  std::string tf = "auto";
  bool shade = false, json = false;
  bool predict = true;  // the lossy codec's prediction (false: plain Haar, --predictor none)
};
int RunRenderBench(const RenderBenchArgs& args);

// Shaded against unshaded frames of the same camera over a list of azimuths (scene built once,
// caches warm), the median over the views (bench/views_vs_vtk.sh pairs it with VTK's).
struct ViewsBenchArgs {
  std::string input;
  volume::RawOptions raw;
  double target = 0.07, step = 1, elevation = 0, zoom = 1.3, perspective = 30;
  std::vector<double> azimuths{0, 45, 90, 135, 180, 225, 270, 315};
  int width = 512, height = 512, threads = 2, repeats = 5, tile = 16;
  std::string tf;
  bool uncompressed = false, json = false;
};
int RunViewsBench(const ViewsBenchArgs& args);

struct SweepArgs {
  std::string input, csv = "sweep.csv";
  volume::RawOptions raw;
  std::vector<double> targets{0.01, 0.03, 0.05, 0.07, 0.10, 0.20, 1.0};
  std::vector<double> steps{0.25, 0.5, 1.0, 2.0};
  int width = 256, height = 256, threads = 2, repeats = 3;
  std::vector<double> azimuths{0};  // the views; image figures are the worst of them
  double elevation = 0;
  std::string tf = "auto";
  bool predict = true;  // the lossy codec's prediction (false: plain Haar)
};
int RunSweep(const SweepArgs& args);

// The real zerocast-master driven by fake workers that answer at once (master_load.cpp).
struct MasterLoadArgs {
  std::string master, volume, token;
  int master_pid = 0, workers = 96, frames = 5, width = 512, height = 1024, tile = 8;
  double zoom = 1;
  bool json = false;
};
int RunMasterLoad(const MasterLoadArgs& args);

// Discrete-event simulation of a farm driving the master's real TileScheduler (farm_sim.cpp).
struct SimulateArgs {
  std::string volume, csv, tf = "auto";
  int width = 512, height = 1024, threads = 1, measure_threads = 2, credits = 8, refill = 0,
      tail = 1;  // SchedulerOptions::tail_credits_per_thread (0 = full windows to the end)
  std::vector<int> tiles{8};
  std::vector<int> workers{1, 2, 4, 16, 96, 1000};
  std::vector<double> speeds;  // per worker, cycled; empty = all 1
  double azimuth = 0, elevation = 0, step = 0.5, zoom = 1;
  double latency_s = 50e-6, bandwidth_bps = 1e9;
  double master_syscall_us = 10, worker_io_us = 10;
  // zerocast-master --io-threads: with more than one, a message's system calls and parsing
  // (master_syscall_us) run on one of these threads in parallel, and the scheduling strand pays
  // master_serial_us per message (measured: bench/master_load.sh).
  int master_io_threads = 1;
  double master_serial_us = 2.5;
  bool cold_setup = false;      // every worker builds the job's visibility (first frame of a TF)
  bool steal = false;           // SchedulerOptions::steal_queued
  std::string pixels = "byte";  // results' pixel format: byte (PNG, TIFF output) or float (EXR)
  // Measured costs (per tile size) written to / replayed from a JSON file, so policies can be
  // compared on identical inputs on a noisy machine.
  std::string costs_out, costs_in;
  bool timeline = false;
  std::string order = "index";  // pool order: index, costliest, cheap-last (by tile cost)
  std::string hint_costs;  // costs file whose tile costs order the pool (else the real)  // print
                           // when the pool ran dry and the idle share over the frame
  bool json = false;
};
int RunSimulate(const SimulateArgs& args);

// Fig. 3 of the paper: getting the cells a worker needs by reconstruction (decoding them from
// the local compressed volume) or by redistribution (fetching them from the workers that own
// them, the redistribute mode's cell servers). One process per role:
//   serve:  holds part I of N decoded and serves it until SIGTERM/SIGINT
//   fetch:  fetches every cell of the set that part I does not own from the other parts
//   decode: decodes every cell of the set, as a compressed-mode worker must
struct CellsArgs {
  std::string volume;  // .zcv
  std::string mode;    // serve | fetch | decode
  uint32_t part = 0, parts = 1;
  std::string listen;              // serve: HOST:PORT
  std::vector<std::string> peers;  // fetch: HOST:PORT of part 0 .. N-1 (its own is unused)
  std::string token_file;
  std::string set = "all";  // all | visible (cells the TF can make visible, with their rim)
  std::string tf = "auto";
  uint32_t batch = 256;  // cells per request
  bool verify = false;   // fetch: compare every fetched cell with a local decode (not timed)
};
int RunCells(const CellsArgs& args);

}  // namespace zc::bench
