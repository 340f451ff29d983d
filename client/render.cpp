// zerocast render: the flags become a job (render_flags.h); the job renders here or on a farm
// (farm_render.h); the frame is written with its provenance and reported.
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "client/commands.h"
#include "client/farm_render.h"
#include "client/render_flags.h"
#include "client/rendered.h"
#include "common/codec/zcv_file.h"
#include "common/farm/job_spec.h"
#include "common/image/image_io.h"
#include "common/render/frame_renderer.h"
#include "common/util/check.h"
#include "common/util/progress.h"
#include "common/util/strings.h"
#include "common/volume/io.h"

namespace zc::client {
namespace {

// The job in this process, through the worker's own conversion of a job to a request.
Rendered RenderHere(const RenderFlags& flags, const proto::JobSubmit& job) {
  // Open the volume; `seconds` counts everything after this point.
  std::unique_ptr<codec::ZcvFile> zcv;
  std::unique_ptr<volume::Volume> dense_volume;
  const bool is_zcv = EndsWith(ToLower(flags.volume), ".zcv");
  if (is_zcv)
    zcv = codec::ZcvFile::Open(flags.volume);
  else
    dense_volume = std::make_unique<volume::Volume>(flags.raw.Read(flags.volume));
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<render::VolumeSource> source;
  if (is_zcv)
    source = std::make_unique<render::CompressedSource>(zcv->volume());
  else
    source = std::make_unique<render::DenseSource>(*dense_volume);
  render::RenderRequest request = farm::ToRenderRequest(job, *source);
  request.skipping = !flags.no_skip;
  const render::Scene scene(*source, request);
  render::FrameOptions options;
  options.tile_width = static_cast<int>(job.tile_width());
  options.tile_height = static_cast<int>(job.tile_height());
  options.threads = flags.threads;
  const int64_t tiles = static_cast<int64_t>(
      render::SplitIntoTiles(request.width, request.height, options.tile_width, options.tile_height)
          .size());
  ProgressBar bar("render", tiles, !flags.json);
  options.progress = [&bar](int64_t, int64_t) { bar.Advance(); };
  Rendered out;
  out.frame = render::RenderFrame(scene, options);
  bar.Finish();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (zcv) out.volume_sha256 = zcv->Sha256();
  out.tf_json = request.tf.ToJson();
  out.affine = source->frame().affine();
  const auto orientation = zcv ? (zcv->info().has_orientation ? zcv->info().orientation_source
                                                              : volume::OrientationSource::kNone)
                               : (dense_volume->has_orientation ? dense_volume->orientation_source
                                                                : volume::OrientationSource::kNone);
  out.orientation_source = volume::OrientationSourceName(orientation);
  return out;
}

// The image with its provenance (zerocast:* metadata).
void WriteImage(const RenderFlags& flags, const proto::JobSubmit& job, Rendered& out) {
  const render::Frame& frame = out.frame;
  image::FloatImage img{frame.width, frame.height, frame.channels, std::move(out.frame.pixels)};
  const nlohmann::json camera = {{"azimuth", job.azimuth()},
                                 {"elevation", job.elevation()},
                                 {"zoom", job.zoom()},
                                 {"perspective_fov", job.perspective_fov()}};
  std::vector<std::pair<std::string, std::string>> meta = {
      {"zerocast:version", ZC_VERSION},
      {"zerocast:volume", flags.volume},
      {"zerocast:camera", camera.dump()},
      {"zerocast:transfer_function", out.tf_json},
      {"zerocast:step", std::to_string(job.step())},
      {"zerocast:ert", std::to_string(job.ert())},
  };
  if (!out.volume_sha256.empty()) meta.emplace_back("zerocast:volume_sha256", out.volume_sha256);
  const std::string view =
      render::ViewName({job.azimuth(), job.elevation(), job.zoom(), job.perspective_fov()});
  meta.emplace_back("zerocast:view", view.empty() ? "custom" : view);
  if (out.affine) {
    const bool oriented = out.orientation_source != "none";
    meta.emplace_back("zerocast:world_frame",
                      oriented ? "RAS mm (patient), orientation " +
                                     volume::OrientationLetters(*out.affine) + " from " +
                                     out.orientation_source
                               : "RAS mm (patient) assumed: no orientation, index axes read "
                                 "as R, A, S");
    meta.emplace_back("zerocast:affine", volume::FormatAffine(*out.affine));
  }
  if (flags.farm()) meta.emplace_back("zerocast:master", flags.master);
  image::WriteImage(flags.output, img, meta);
}

// --stats on stderr and --json on stdout (docs/design.md §8: the keys are relied on outside).
void Report(const RenderFlags& flags, const proto::JobSubmit& job, const Rendered& out) {
  const render::Frame& frame = out.frame;
  const auto& c = frame.counters;
  if (flags.stats)
    std::fprintf(stderr,
                 "render: %.3f s, %d tiles, %llu samples, %llu skipped, %llu cells decoded, %llu "
                 "cache hits, "
                 "%llu rays terminated early\n",
                 out.seconds, static_cast<int>(frame.tiles),
                 static_cast<unsigned long long>(c.samples),
                 static_cast<unsigned long long>(c.samples_skipped),
                 static_cast<unsigned long long>(c.cells_decoded),
                 static_cast<unsigned long long>(c.cache_hits),
                 static_cast<unsigned long long>(c.rays_terminated));
  if (!flags.json) return;
  nlohmann::json j = {{"seconds", out.seconds},
                      {"samples", c.samples},
                      {"samples_skipped", c.samples_skipped},
                      {"cells_decoded", c.cells_decoded},
                      {"cache_hits", c.cache_hits},
                      {"rays_terminated", c.rays_terminated},
                      {"bricks_assembled", c.bricks_assembled},
                      {"image", flags.output},
                      {"width", job.width()},
                      {"height", job.height()},
                      {"tiles", frame.tiles},
                      {"volume", flags.volume},
                      {"compressed", !out.volume_sha256.empty()}};
  if (flags.farm()) {
    j["master"] = flags.master;
    j["workers"] = nlohmann::json::array();
    j["master_seconds"] = out.master_seconds;
    j["background_tiles"] = out.background_tiles;
    j["partitions"] = out.totals.partitions();  // redistribute: parts; 0 = compressed mode
    j["cells_fetched"] = out.totals.cells_fetched();
    j["fetch_bytes"] = out.totals.fetch_bytes();
    j["fetch_seconds"] = out.totals.fetch_seconds();
    for (const auto& w : out.workers)  // thread-seconds of this job, as the worker measured
      j["workers"].push_back({{"name", w.name()},
                              {"tiles", w.tiles()},
                              {"busy_seconds", w.busy_seconds()},
                              {"idle_seconds", w.idle_seconds()},
                              {"send_seconds", w.send_seconds()},
                              {"setup_seconds", w.setup_seconds()}});
  }
  std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace

void RegisterRender(CLI::App& app) {
  auto flags = std::make_shared<RenderFlags>();
  CLI::App* cmd =
      app.add_subcommand("render", "Ray-cast a volume (.zcv or any readable input) to an image");
  flags->Add(cmd);
  cmd->callback([flags] {
    flags->CheckCombination();
    const proto::JobSubmit job = flags->ToJob();
    Rendered out;
    if (flags->farm()) {
      out = RenderOnFarm(job, flags->master, flags->token_file, !flags->json, flags->timeout);
      out.tf_json = flags->tf;
    } else {
      out = RenderHere(*flags, job);
    }
    WriteImage(*flags, job, out);
    if (!flags->json) std::fprintf(stderr, "wrote %s\n", flags->output.c_str());
    Report(*flags, job, out);
  });
}

}  // namespace zc::client
