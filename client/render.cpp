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
#include "client/sequence.h"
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

// Jobs rendered in this process, through the worker's own conversion of a job to a request;
// the volume is opened once for every frame of a sequence.
class LocalRenderer {
 public:
  explicit LocalRenderer(const RenderFlags& flags) : flags_(flags) {
    if (EndsWith(ToLower(flags.volume), ".zcv")) {
      zcv_ = codec::ZcvFile::Open(flags.volume);
      source_ = std::make_unique<render::CompressedSource>(zcv_->volume());
    } else {
      dense_volume_ = std::make_unique<volume::Volume>(flags.raw.Read(flags.volume));
      source_ = std::make_unique<render::DenseSource>(*dense_volume_);
    }
  }

  // `seconds` counts from here: the volume is open.
  Rendered Render(const proto::JobSubmit& job, bool show_progress) const {
    const auto start = std::chrono::steady_clock::now();
    render::RenderRequest request = farm::ToRenderRequest(job, *source_);
    request.skipping = !flags_.no_skip;
    const render::Scene scene(*source_, request);
    render::FrameOptions options;
    options.tile_width = static_cast<int>(job.tile_width());
    options.tile_height = static_cast<int>(job.tile_height());
    options.threads = flags_.threads;
    const int64_t tiles =
        static_cast<int64_t>(render::SplitIntoTiles(request.width, request.height,
                                                    options.tile_width, options.tile_height)
                                 .size());
    ProgressBar bar("render", tiles, show_progress);
    options.progress = [&bar](int64_t, int64_t) { bar.Advance(); };
    Rendered out;
    out.frame = render::RenderFrame(scene, options);
    bar.Finish();
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (zcv_) out.volume_sha256 = zcv_->Sha256();
    out.tf_json = request.tf.ToJson();
    out.affine = source_->frame().affine();
    const bool oriented = zcv_ ? zcv_->info().has_orientation : dense_volume_->has_orientation;
    out.orientation_source = volume::OrientationSourceName(
        !oriented ? volume::OrientationSource::kNone
                  : (zcv_ ? zcv_->info().orientation_source : dense_volume_->orientation_source));
    return out;
  }

 private:
  const RenderFlags& flags_;
  std::unique_ptr<codec::ZcvFile> zcv_;
  std::unique_ptr<volume::Volume> dense_volume_;
  std::unique_ptr<render::VolumeSource> source_;
};

// The image's provenance (zerocast:* metadata).
std::vector<std::pair<std::string, std::string>> Provenance(const RenderFlags& flags,
                                                            const proto::JobSubmit& job,
                                                            const Rendered& out) {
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
  return meta;
}

// Hands the frame's pixels over to the image: `out.frame.pixels` is empty afterwards.
image::FloatImage TakeImage(Rendered& out) {
  const render::Frame& frame = out.frame;
  return {frame.width, frame.height, frame.channels, std::move(out.frame.pixels)};
}

// --stats on stderr, and the --json object (docs/design.md §8: the keys are relied on outside).
nlohmann::json Report(const RenderFlags& flags, const proto::JobSubmit& job, const Rendered& out,
                      const std::string& image_file) {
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
  if (!flags.json) return {};
  nlohmann::json j = {{"seconds", out.seconds},
                      {"samples", c.samples},
                      {"samples_skipped", c.samples_skipped},
                      {"cells_decoded", c.cells_decoded},
                      {"cache_hits", c.cache_hits},
                      {"rays_terminated", c.rays_terminated},
                      {"bricks_assembled", c.bricks_assembled},
                      {"image", image_file},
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
  return j;
}

// Every frame of a sequence, each written as it completes (numbered files) or all at the end
// (an animated .gif); --json gives one object with a "frames" array of the frames' objects.
void RenderSequence(const RenderFlags& flags, const std::vector<proto::JobSubmit>& jobs) {
  const SequenceOutput output = SequenceOutputFor(flags.output, static_cast<int>(jobs.size()));
  const auto start = std::chrono::steady_clock::now();
  std::vector<image::FloatImage> animation(output.animation ? jobs.size() : 0);
  std::vector<nlohmann::json> reports(jobs.size());
  std::vector<std::pair<std::string, std::string>> first_provenance;
  auto finished = [&](size_t i, Rendered&& out) {
    if (i == 0) first_provenance = Provenance(flags, jobs[i], out);
    if (output.animation) {
      reports[i] = Report(flags, jobs[i], out, flags.output);
      animation[i] = TakeImage(out);
      return;
    }
    const std::string file = output.FrameFile(static_cast<int>(i));
    image::WriteImage(file, TakeImage(out), Provenance(flags, jobs[i], out));
    reports[i] = Report(flags, jobs[i], out, file);
  };
  if (flags.farm()) {
    RenderSequenceOnFarm(jobs, flags.master, flags.token_file, !flags.json, flags.timeout,
                         [&](size_t i, Rendered&& out) {
                           out.tf_json = flags.tf;
                           finished(i, std::move(out));
                         });
  } else {
    const LocalRenderer renderer(flags);
    ProgressBar bar("sequence", static_cast<int64_t>(jobs.size()), !flags.json);
    for (size_t i = 0; i < jobs.size(); ++i) {
      finished(i, renderer.Render(jobs[i], false));
      bar.Advance();
    }
    bar.Finish();
  }
  if (output.animation) {
    auto meta = first_provenance;  // the first frame's camera; the others turn from it
    meta.emplace_back("zerocast:frames", std::to_string(jobs.size()));
    image::WriteAnimation(flags.output, animation, flags.fps, meta);
  }
  if (!flags.json) {
    std::fprintf(stderr, "wrote %zu frames: %s\n", jobs.size(),
                 output.animation ? flags.output.c_str()
                                  : (output.FrameFile(0) + " ... " +
                                     output.FrameFile(static_cast<int>(jobs.size()) - 1))
                                        .c_str());
    return;
  }
  const nlohmann::json j = {
      {"frames", reports},
      {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()},
      {"image", flags.output}};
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
    if (flags->sequence()) return RenderSequence(*flags, flags->ToJobs());
    const proto::JobSubmit job = flags->ToJob();
    Rendered out;
    if (flags->farm()) {
      out = RenderOnFarm(job, flags->master, flags->token_file, !flags->json, flags->timeout);
      out.tf_json = flags->tf;
    } else {
      out = LocalRenderer(*flags).Render(job, !flags->json);
    }
    const auto provenance = Provenance(*flags, job, out);
    image::WriteImage(flags->output, TakeImage(out), provenance);
    if (!flags->json) std::fprintf(stderr, "wrote %s\n", flags->output.c_str());
    const nlohmann::json report = Report(*flags, job, out, flags->output);
    if (flags->json) std::printf("%s\n", report.dump(2).c_str());
  });
}

}  // namespace zc::client
