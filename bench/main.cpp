// zerocast-bench: benchmarks that print ratios against a baseline measured in the same run.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "bench/bench_commands.h"
#include "common/net/auth.h"
#include "common/util/check.h"
#include "common/util/strings.h"

// One long function: the flag table of every subcommand, read top to bottom like --help.
int main(int argc, char** argv) {
  CLI::App app{"ZeroCast benchmarks (ratios against a baseline measured in the same run)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("zerocast-bench ") + ZC_VERSION);
  zc::bench::CodecBenchArgs codec;
  std::string target = "7%", dims, type, spacing, endian = "little";
  double visible_min = NAN;
  CLI::App* c =
      app.add_subcommand("codec", "Voxel reconstruction vs uncompressed access (paper Fig. 1)");
  c->add_option("VOLUME", codec.input, "volume file (any readable input)")->required();
  c->add_option("--target", target, "target ratio for the access benchmarks")
      ->capture_default_str();
  c->add_option("--dims", dims, "raw input: X,Y,Z");
  c->add_option("--type", type, "raw input: u8|u16|i16|f32");
  c->add_option("--spacing", spacing, "raw input: SX,SY,SZ");
  c->add_option("--endian", endian, "raw input: little|big");
  c->add_option("--repeats", codec.repeats, "timed repeats per side (median)")
      ->capture_default_str();
  c->add_option("--fetches", codec.random_fetches, "random voxel fetches")->capture_default_str();
  c->add_option("--visible-min", visible_min,
                "cells with values >= this (data units) are visible "
                "(default: Otsu threshold of the histogram)");
  c->add_flag("--no-zfp", codec.no_zfp, "skip the zfp peer");
  c->add_flag("--json", codec.json, "print one JSON object");

  zc::bench::MakeCtArgs ct;
  std::string ct_dims = "512,512,1440";
  CLI::App* m = app.add_subcommand("make-ct",
                                   "Derive a Visible-Man-sized CT-like u16 volume from a real one");
  m->add_option("INPUT", ct.input, "source volume (e.g. the Colin27 head)")->required();
  m->add_option("-o,--output", ct.output, "output .raw (a .raw.json sidecar is written beside it)")
      ->required();
  m->add_option("--dims", ct_dims, "output X,Y,Z")->capture_default_str();
  m->add_option("--seed", ct.seed, "noise seed")->capture_default_str();
  zc::bench::RenderBenchArgs rb;
  std::string rb_target = "7%", rb_size = "512x512";
  CLI::App* r = app.add_subcommand(
      "render", "Renderer ratios: compressed vs uncompressed, skipping, ERT, threads");
  r->add_option("VOLUME", rb.input, "volume file (any readable input)")->required();
  r->add_option("--target", rb_target, "compression target")->capture_default_str();
  r->add_option("--size", rb_size, "WxH")->capture_default_str();
  r->add_option("--step", rb.step, "step")->capture_default_str();
  r->add_option("--tf", rb.tf, "preset or .json")->capture_default_str();
  r->add_option("--azimuth", rb.azimuth, "degrees");
  r->add_option("--elevation", rb.elevation, "degrees");
  r->add_option("--threads", rb.threads, "threads")->capture_default_str();
  r->add_option("--repeats", rb.repeats, "timed repeats per side (median)")->capture_default_str();
  r->add_option("--tile", rb.tile, "tile edge")->capture_default_str();
  r->add_option("--cell-cache-mib", rb.cell_cache_mib, "each render thread's cell cache (MiB)")
      ->check(CLI::Range(size_t{1}, size_t{1} << 20))
      ->capture_default_str();
  r->add_flag("--shade", rb.shade, "shading on");
  std::string rb_predictor = "lifting";
  r->add_option("--predictor", rb_predictor, "the lossy codec's predictor: lifting or none")
      ->check(CLI::IsMember({"lifting", "none"}))
      ->capture_default_str();
  r->add_flag("--json", rb.json, "print one JSON object");

  zc::bench::ViewsBenchArgs vb;
  std::string vb_target = "7%", vb_size = "512x512", vb_azimuths = "0,45,90,135,180,225,270,315";
  CLI::App* vw = app.add_subcommand(
      "views", "Shaded vs unshaded frames of the same cameras over a turn of azimuths");
  vw->add_option("VOLUME", vb.input, "volume file (any readable input)")->required();
  vw->add_option("--tf", vb.tf, "preset or .json")->required();
  vw->add_option("--target", vb_target, "compression target")->capture_default_str();
  vw->add_option("--size", vb_size, "WxH")->capture_default_str();
  vw->add_option("--step", vb.step, "step")->capture_default_str();
  vw->add_option("--azimuths", vb_azimuths, "degrees, comma-separated")->capture_default_str();
  vw->add_option("--elevation", vb.elevation, "degrees")->capture_default_str();
  vw->add_option("--zoom", vb.zoom, "zoom")->capture_default_str();
  vw->add_option("--perspective", vb.perspective, "field of view in degrees, 0 = orthographic")
      ->capture_default_str();
  vw->add_option("--threads", vb.threads, "threads")->capture_default_str();
  vw->add_option("--repeats", vb.repeats, "timed repeats per frame (median)")
      ->capture_default_str();
  vw->add_option("--tile", vb.tile, "tile edge")->capture_default_str();
  vw->add_flag("--uncompressed", vb.uncompressed, "render the volume uncompressed");
  vw->add_flag("--json", vb.json, "print one JSON object");

  zc::bench::SweepArgs sw;
  std::string sw_size = "256x256", sw_targets = "1,3,5,7,10,20,100", sw_steps = "0.25,0.5,1,2",
              sw_azimuths = "0";
  CLI::App* sp = app.add_subcommand(
      "sweep",
      "Accuracy/speed trade: targets x steps -> volume PSNR, face ratio, shaded and unshaded "
      "image PSNR and foreground SSIM, time (CSV)");
  sp->add_option("VOLUME", sw.input, "volume file (any readable input)")->required();
  sp->add_option("--csv", sw.csv, "output CSV")->capture_default_str();
  sp->add_option("--size", sw_size, "WxH")->capture_default_str();
  sp->add_option("--targets", sw_targets, "percentages")->capture_default_str();
  sp->add_option("--steps", sw_steps, "steps")->capture_default_str();
  sp->add_option("--tf", sw.tf, "preset or .json")->capture_default_str();
  sp->add_option("--azimuths", sw_azimuths,
                 "views, degrees, comma-separated (image figures: the worst view)")
      ->capture_default_str();
  sp->add_option("--elevation", sw.elevation, "degrees");
  sp->add_option("--threads", sw.threads, "threads")->capture_default_str();
  std::string sw_predictor = "lifting";
  sp->add_option("--predictor", sw_predictor, "the lossy codec's predictor: lifting or none")
      ->check(CLI::IsMember({"lifting", "none"}))
      ->capture_default_str();
  sp->add_option("--repeats", sw.repeats, "timed repeats (median)")->capture_default_str();
  zc::bench::SimulateArgs sim;
  std::string sim_size = "512x1024", sim_tiles = "8", sim_workers = "1,2,4,16,96,1000", sim_speeds;
  double sim_latency_us = 50, sim_mbit = 1000;
  CLI::App* sm = app.add_subcommand(
      "simulate", "Farm simulation driving the master's real scheduler (tile costs measured)");
  sm->add_option("VOLUME", sim.volume, ".zcv file")->required();
  sm->add_option("--size", sim_size, "frame WxH")->capture_default_str();
  sm->add_option("--tiles", sim_tiles, "square tile sizes, comma-separated")->capture_default_str();
  sm->add_option("--workers", sim_workers, "worker counts; speedup is against the first")
      ->capture_default_str();
  sm->add_option("--threads", sim.threads, "render threads per worker")->capture_default_str();
  sm->add_option("--speeds", sim_speeds, "relative worker speeds, cycled (e.g. 1,1,0.5)");
  sm->add_option("--latency-us", sim_latency_us, "one-way link latency")->capture_default_str();
  sm->add_option("--mbit", sim_mbit, "link bandwidth, Mbit/s")->capture_default_str();
  sm->add_option("--master-syscall-us", sim.master_syscall_us,
                 "master's system cost per message (socket calls, event loop)")
      ->capture_default_str();
  sm->add_option("--master-io-threads", sim.master_io_threads,
                 "the master's network threads (zerocast-master --io-threads); above 1 the "
                 "system cost per message runs on them in parallel")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  sm->add_option("--master-serial-us", sim.master_serial_us,
                 "with --master-io-threads > 1: the scheduling strand's cost per message")
      ->capture_default_str();
  sm->add_option("--worker-io-us", sim.worker_io_us, "worker io thread's cost per message")
      ->capture_default_str();
  sm->add_option("--credits", sim.credits, "tiles in flight per worker thread")
      ->capture_default_str();
  sm->add_option("--refill", sim.refill, "refill batch (0 = half the window)")
      ->capture_default_str();
  sm->add_option("--tail", sim.tail,
                 "guided tail: tiles per thread at the end (0 = off; zerocast-master --tail)")
      ->capture_default_str();
  sm->add_flag("--steal", sim.steal,
               "end of frame: take queued tiles from deeper queues before duplicating "
               "(zerocast-master --steal)");
  sm->add_option("--pixels", sim.pixels,
                 "results' pixel format: byte (what a PNG or TIFF render sends) or float (EXR)")
      ->check(CLI::IsMember({"byte", "float"}))
      ->capture_default_str();
  sm->add_option("--order", sim.order,
                 "pool order: index, costliest (by tile cost) or cheap-last (the cheapest "
                 "quarter last)")
      ->capture_default_str()
      ->check(CLI::IsMember({"index", "costliest", "cheap-last"}));
  sm->add_option("--hint-costs", sim.hint_costs,
                 "a --save-costs file (e.g. of another view) whose tile costs give --order");
  sm->add_flag("--timeline", sim.timeline,
               "print when the pool ran dry and the workers' idle share over the frame");
  sm->add_option("--save-costs", sim.costs_out, "write the measured costs to a JSON file");
  sm->add_option("--load-costs", sim.costs_in,
                 "replay costs saved by --save-costs instead of measuring (same volume, view, "
                 "size and tiles)");
  sm->add_option("--measure-threads", sim.measure_threads, "threads timing the tiles")
      ->capture_default_str();
  sm->add_option("--tf", sim.tf, "preset")->capture_default_str();
  sm->add_option("--step", sim.step, "sample step")->capture_default_str();
  sm->add_option("--azimuth", sim.azimuth, "degrees");
  sm->add_option("--zoom", sim.zoom, "camera zoom")->capture_default_str();
  sm->add_option("--elevation", sim.elevation, "degrees");
  sm->add_option("--csv", sim.csv, "also write a CSV");
  sm->add_flag("--cold-setup", sim.cold_setup,
               "charge the full per-job set-up (default: a later frame of the same TF)");
  sm->add_flag("--json", sim.json, "print JSON");
  zc::bench::CellsArgs cells;
  std::string cells_part = "0/1", cells_peers;
  CLI::App* ce = app.add_subcommand(
      "cells", "Reconstruction vs redistribution of the cells a worker needs (paper Fig. 3)");
  ce->add_option("MODE", cells.mode, "serve | fetch | decode")->required();
  ce->add_option("VOLUME", cells.volume, ".zcv file")->required();
  ce->add_option("--part", cells_part, "I/N: this process's part")->capture_default_str();
  ce->add_option("--listen", cells.listen, "serve: HOST:PORT")->capture_default_str();
  ce->add_option("--peers", cells_peers, "fetch: HOST:PORT of every part, comma-separated");
  ce->add_option("--token-file", cells.token_file, "shared secret");
  ce->add_option("--set", cells.set, "all | visible (cells the TF can make visible)")
      ->capture_default_str();
  ce->add_option("--tf", cells.tf, "preset or .json, for --set visible")->capture_default_str();
  ce->add_option("--batch", cells.batch, "cells per request")->capture_default_str();
  ce->add_flag("--verify", cells.verify, "compare every fetched cell with a local decode");
  zc::bench::MasterLoadArgs load;
  std::string load_size = "512x1024", load_token_file;
  CLI::App* ml = app.add_subcommand(
      "master-load",
      "The real zerocast-master under fake workers that answer at once: its CPU per message");
  ml->add_option("--master", load.master, "HOST:PORT of a running zerocast-master")->required();
  ml->add_option("--master-pid", load.master_pid, "its process id (CPU time from /proc)")
      ->required();
  ml->add_option("--volume", load.volume, "a volume the master serves")->required();
  ml->add_option("--workers", load.workers, "fake workers")->capture_default_str();
  ml->add_option("--frames", load.frames, "measured frames (after one warm-up frame)")
      ->capture_default_str();
  ml->add_option("--size", load_size, "frame WxH")->capture_default_str();
  ml->add_option("--tile", load.tile, "square tile size")->capture_default_str();
  ml->add_option("--zoom", load.zoom, "camera zoom")->capture_default_str();
  ml->add_option("--token-file", load_token_file, "the master's shared secret");
  ml->add_flag("--json", load.json, "print JSON");
  try {
    app.parse(argc, argv);
    if (ml->parsed()) {
      const auto s = zc::ParseSize(load_size, "--size");
      load.width = static_cast<int>(s[0]);
      load.height = static_cast<int>(s[1]);
      if (!load_token_file.empty()) load.token = zc::net::ReadTokenFile(load_token_file);
      return zc::bench::RunMasterLoad(load);
    }
    if (ce->parsed()) {
      const auto slash = cells_part.find('/');
      if (slash == std::string::npos)
        throw zc::Error("--part must be I/N, got '" + cells_part + "'");
      cells.part = static_cast<uint32_t>(zc::ParseInt(cells_part.substr(0, slash), "--part"));
      cells.parts = static_cast<uint32_t>(zc::ParseInt(cells_part.substr(slash + 1), "--part"));
      for (const auto& p : zc::Split(cells_peers, ','))
        if (!p.empty()) cells.peers.push_back(p);
      return zc::bench::RunCells(cells);
    }
    if (sm->parsed()) {
      const auto s = zc::ParseSize(sim_size, "--size");
      sim.width = static_cast<int>(s[0]);
      sim.height = static_cast<int>(s[1]);
      sim.tiles.clear();
      for (const auto& t : zc::Split(sim_tiles, ','))
        sim.tiles.push_back(static_cast<int>(zc::ParseDouble(t, "--tiles")));
      sim.workers.clear();
      for (const auto& t : zc::Split(sim_workers, ','))
        sim.workers.push_back(static_cast<int>(zc::ParseDouble(t, "--workers")));
      for (const auto& t : zc::Split(sim_speeds, ','))
        if (!t.empty()) sim.speeds.push_back(zc::ParseDouble(t, "--speeds"));
      for (int v : sim.tiles)
        if (v < 1) throw zc::Error("--tiles: sizes must be >= 1");
      for (int v : sim.workers)
        if (v < 1) throw zc::Error("--workers: counts must be >= 1");
      for (double v : sim.speeds)
        if (!(v > 0)) throw zc::Error("--speeds: speeds must be > 0");
      if (!(sim_latency_us >= 0) || !(sim_mbit > 0))
        throw zc::Error("--latency-us must be >= 0 and --mbit > 0");
      sim.latency_s = sim_latency_us * 1e-6;
      sim.bandwidth_bps = sim_mbit * 1e6;
      return zc::bench::RunSimulate(sim);
    }
    if (r->parsed()) {
      rb.target = zc::ParsePercent(rb_target, "--target");
      rb.predict = rb_predictor == "lifting";
      const auto s = zc::ParseSize(rb_size, "--size");
      rb.width = static_cast<int>(s[0]);
      rb.height = static_cast<int>(s[1]);
      return zc::bench::RunRenderBench(rb);
    }
    if (vw->parsed()) {
      vb.target = zc::ParsePercent(vb_target, "--target");
      const auto s = zc::ParseSize(vb_size, "--size");
      vb.width = static_cast<int>(s[0]);
      vb.height = static_cast<int>(s[1]);
      vb.azimuths.clear();
      for (const auto& t : zc::Split(vb_azimuths, ','))
        vb.azimuths.push_back(zc::ParseDouble(t, "--azimuths"));
      if (vb.azimuths.empty()) throw zc::Error("--azimuths: at least one azimuth");
      if (vb.repeats < 1 || vb.threads < 1 || vb.tile < 1)
        throw zc::Error("--repeats, --threads and --tile must be >= 1");
      return zc::bench::RunViewsBench(vb);
    }
    if (sp->parsed()) {
      const auto s = zc::ParseSize(sw_size, "--size");
      sw.width = static_cast<int>(s[0]);
      sw.height = static_cast<int>(s[1]);
      sw.targets.clear();
      for (const auto& t : zc::Split(sw_targets, ','))
        sw.targets.push_back(zc::ParseDouble(t, "--targets") / 100.0);
      sw.steps.clear();
      for (const auto& t : zc::Split(sw_steps, ','))
        sw.steps.push_back(zc::ParseDouble(t, "--steps"));
      sw.azimuths.clear();
      for (const auto& t : zc::Split(sw_azimuths, ','))
        sw.azimuths.push_back(zc::ParseDouble(t, "--azimuths"));
      sw.predict = sw_predictor == "lifting";
      return zc::bench::RunSweep(sw);
    }
    if (c->parsed()) {
      codec.target = zc::ParsePercent(target, "--target");
      if (!dims.empty()) {
        const auto d = zc::ParseInt3(dims, "--dims");
        codec.raw.dims = std::array<int64_t, 3>{d[0], d[1], d[2]};
      }
      if (!type.empty()) codec.raw.type = zc::volume::ParseVoxelType(type);
      if (!spacing.empty()) codec.raw.spacing = zc::ParseDouble3(spacing, "--spacing");
      codec.raw.big_endian = zc::ToLower(endian) == "big";
      if (!std::isnan(visible_min)) codec.visible_min = visible_min;
      return zc::bench::RunCodecBench(codec);
    }
    if (m->parsed()) {
      const auto d = zc::ParseInt3(ct_dims, "--dims");
      ct.dims = {d[0], d[1], d[2]};
      return zc::bench::RunMakeCt(ct);
    }
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
