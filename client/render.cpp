#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "client/commands.h"
#include "client/farm_connection.h"
#include "client/volume_flags.h"
#include "common/codec/zcv_file.h"
#include "common/farm/job_spec.h"
#include "common/image/image_io.h"
#include "common/render/frame_renderer.h"
#include "common/render/presets.h"
#include "common/util/check.h"
#include "common/util/progress.h"
#include "common/util/strings.h"
#include "common/volume/io.h"

namespace zc::client {
namespace {

// What a local or a farm render hands to the output stage.
struct Rendered {
  render::Frame frame;
  double seconds = 0;
  std::string volume_sha256;
  std::vector<proto::WorkerTiles> workers;  // farm only
  double master_seconds = 0;                // farm only: the master's job start → last tile
  uint32_t background_tiles = 0;            // farm only: tiles the master filled itself
  proto::FrameResult totals;                // farm only: the master's totals (no pixels)
  std::optional<volume::Affine> affine;     // the volume's index → world affine
  std::string orientation_source = "none";  // where it came from (orientation.h names)
};

}  // namespace

void RegisterRender(CLI::App& app) {
  struct Args {
    std::string volume, output, size = "512x512", tf = "auto", background = "0,0,0", tile = "16x16";
    double azimuth = 0, elevation = 0, zoom = 1, fov = 0, step = 0.5, ert = 0.99;
    bool shade = false, no_shade = false, alpha = false, stats = false, json = false,
         no_skip = false, redistribute = false;
    int threads = 0;
    std::string master, token_file, view;
    VolumeFlags flags;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd =
      app.add_subcommand("render", "Ray-cast a volume (.zcv or any readable input) to an image");
  cmd->add_option("VOLUME", args->volume,
                  ".zcv file, or any input `compress` reads (rendered uncompressed)")
      ->required();
  cmd->add_option("-o,--output", args->output, "image: .png, .exr, .tif")->required();
  cmd->add_option("--size", args->size, "WxH pixels")->capture_default_str();
  CLI::Option* azimuth =
      cmd->add_option("--azimuth", args->azimuth,
                      "degrees about the patient's superior axis; 0 is the anterior view, 90 the "
                      "patient's left side")
          ->capture_default_str();
  CLI::Option* elevation =
      cmd->add_option("--elevation", args->elevation, "degrees in [-90, 90]; positive looks down")
          ->capture_default_str();
  cmd->add_option("--view", args->view,
                  "a named view: anterior, posterior, left, right, superior, inferior (instead of "
                  "--azimuth/--elevation)")
      ->excludes(azimuth)
      ->excludes(elevation);
  cmd->add_option("--zoom", args->zoom, "magnification")->capture_default_str();
  cmd->add_option("--perspective", args->fov,
                  "perspective camera with this field of view (degrees)");
  cmd->add_option("--tf", args->tf,
                  "transfer function: a preset (auto, ct-skin, ct-bone, mri) or a .json file")
      ->capture_default_str();
  cmd->add_option("--step", args->step, "sample spacing in units of the smallest voxel spacing")
      ->capture_default_str();
  cmd->add_option("--ert", args->ert, "early ray termination opacity (1 = never)")
      ->capture_default_str();
  cmd->add_flag("--shade", args->shade, "Blinn-Phong shading");
  cmd->add_flag("--no-shade", args->no_shade, "no shading, even if the TF file asks for it");
  cmd->add_option("--background", args->background, "R,G,B in 0..1")->capture_default_str();
  cmd->add_flag("--alpha", args->alpha, "write RGBA with associated alpha, no background");
  cmd->add_option("--tile", args->tile, "tile size WxH")->capture_default_str();
  cmd->add_option("--threads", args->threads, "render threads (default: hardware threads)");
  cmd->add_flag("--no-skip", args->no_skip, "disable empty-space skipping (same image, slower)");
  cmd->add_flag("--stats", args->stats, "print render counters to stderr");
  cmd->add_flag("--json", args->json, "print one JSON object on stdout");
  cmd->add_option("--master", args->master,
                  "render on a farm: [zc://]HOST[:PORT] of zerocast-master (VOLUME names a volume "
                  "it serves)")
      ->envname("ZEROCAST_MASTER");
  cmd->add_option("--token-file", args->token_file, "the farm's shared secret")
      ->envname("ZEROCAST_TOKEN_FILE");
  cmd->add_flag("--redistribute", args->redistribute,
                "farm only, the baseline the paper argues against: the volume's decoded cells "
                "are split over the workers started with --peers, which fetch the cells they "
                "lack from each other while rendering (same image)");
  args->flags.Add(cmd);
  cmd->callback([args] {
    if (args->shade && args->no_shade) throw Error("--shade and --no-shade contradict each other");
    // The image writer's own list of formats, checked before the (possibly long) render.
    try {
      (void)image::IsByteOutput(args->output);
    } catch (const Error& e) {
      throw Error(std::string("--output: ") + e.what());
    }
    render::RenderRequest req;
    const auto size = ParseSize(args->size, "--size");
    if (size[0] > 65536 || size[1] > 65536) throw Error("--size: at most 65536x65536");
    req.width = static_cast<int>(size[0]);
    req.height = static_cast<int>(size[1]);
    req.camera = {args->azimuth, args->elevation, args->zoom, args->fov};
    if (!args->view.empty()) {
      render::ApplyView(args->view, &req.camera);  // a view is a pair of angles, here and on a farm
      args->azimuth = req.camera.azimuth_deg;
      args->elevation = req.camera.elevation_deg;
    }
    render::ValidateCameraParams(req.camera);
    req.step = args->step;
    req.ert = args->ert;
    const auto bg = ParseDouble3(args->background, "--background");
    req.background = {static_cast<float>(bg[0]), static_cast<float>(bg[1]),
                      static_cast<float>(bg[2])};
    req.alpha = args->alpha;
    req.skipping = !args->no_skip;
    const auto tile = ParseSize(args->tile, "--tile");
    render::ValidateRequest(req);  // before the (possibly long) volume load

    const proto::Shade shade =
        args->shade ? proto::SHADE_ON : (args->no_shade ? proto::SHADE_OFF : proto::SHADE_DEFAULT);
    Rendered out;
    if (args->redistribute && args->master.empty())
      throw Error("--redistribute needs --master: it splits the volume over a farm's workers");
    if (!args->master.empty()) {
      // Flags that only a local render can honour are refused rather than silently ignored.
      if (args->threads != 0)
        throw Error("--threads applies to local renders; farm workers use their own --threads");
      if (args->no_skip) throw Error("--no-skip applies to local renders only");
      if (!args->flags.dims.empty() || !args->flags.type.empty() || !args->flags.spacing.empty() ||
          !args->flags.orientation.empty() || args->flags.volume_index != 0)
        throw Error(
            "--dims/--type/--spacing/--orientation/--volume-index describe a local input file; "
            "with --master, VOLUME names a volume the master serves");
      // Farm render: the master hands our tiles to its workers; the image is written here.
      proto::JobSubmit job;
      job.set_volume(args->volume);
      job.set_width(static_cast<uint32_t>(req.width));
      job.set_height(static_cast<uint32_t>(req.height));
      job.set_azimuth(args->azimuth);
      job.set_elevation(args->elevation);
      job.set_zoom(args->zoom);
      job.set_perspective_fov(args->fov);
      job.set_transfer_function_json(EndsWith(ToLower(args->tf), ".json")
                                         ? render::TransferFunction::Load(args->tf).ToJson()
                                         : std::string(farm::kPresetPrefix) + args->tf);
      job.set_step(req.step);
      job.set_ert(req.ert);
      job.set_background_r(req.background[0]);
      job.set_background_g(req.background[1]);
      job.set_background_b(req.background[2]);
      job.set_alpha(req.alpha);
      job.set_shade(shade);
      job.set_tile_width(static_cast<uint32_t>(tile[0]));
      job.set_tile_height(static_cast<uint32_t>(tile[1]));
      job.set_redistribute(args->redistribute);
      // An 8-bit file stores bytes: the workers quantize (the same function as the image
      // writer), and the frame crosses the network in a quarter of the bytes.
      job.set_pixel_format(image::IsByteOutput(args->output) ? proto::PIXEL_FORMAT_UINT8
                                                             : proto::PIXEL_FORMAT_FLOAT32);
      farm::ValidateJob(job);
      FarmConnection conn(args->master, args->token_file);
      const auto t0 = std::chrono::steady_clock::now();
      proto::Envelope submit;
      *submit.mutable_job_submit() = job;
      conn.Send(submit);
      proto::Envelope m = conn.ReceiveOrThrow();
      if (!m.has_job_accepted()) throw Error("the master did not accept the job");
      out.volume_sha256 = m.job_accepted().volume_sha256();
      if (m.job_accepted().index_to_world_size() == 12) {
        volume::Affine affine{};
        for (int i = 0; i < 12; ++i)
          affine[static_cast<size_t>(i)] = m.job_accepted().index_to_world(i);
        affine[15] = 1.0;
        out.affine = affine;
        out.orientation_source = m.job_accepted().orientation_source();
      }
      std::unique_ptr<ProgressBar> bar;
      // The frame arrives in bands of rows; the last band carries the totals.
      FloatBuffer pixels;
      const size_t sample_bytes = farm::SampleBytes(job.pixel_format());
      uint32_t rows_received = 0;
      proto::FrameResult last;
      while (true) {
        m = conn.ReceiveOrThrow();
        if (m.has_progress()) {
          if (!bar)
            bar = std::make_unique<ProgressBar>("farm render", m.progress().tiles_total(),
                                                !args->json);
          bar->Set(m.progress().tiles_done());
          continue;
        }
        if (!m.has_frame_result()) continue;
        const auto& band = m.frame_result();
        if (band.width() != static_cast<uint32_t>(req.width) ||
            band.height() != static_cast<uint32_t>(req.height) || band.row0() != rows_received ||
            band.row0() + band.rows() > band.height())
          throw Error("the master sent a frame band out of order or of the wrong size");
        const size_t row_samples = static_cast<size_t>(band.width()) * band.channels();
        if (band.pixels().size() != band.rows() * row_samples * sample_bytes)
          throw Error("the master sent a frame band of the wrong size");
        pixels.resize(static_cast<size_t>(band.height()) * row_samples);
        float* to = pixels.data() + band.row0() * row_samples;
        if (sample_bytes == 1) {  // b / 255 quantizes back to b when the image is written
          const auto* from = reinterpret_cast<const uint8_t*>(band.pixels().data());
          for (size_t i = 0; i < band.pixels().size(); ++i) to[i] = from[i] / 255.0f;
        } else {
          std::memcpy(to, band.pixels().data(), band.pixels().size());
        }
        rows_received += band.rows();
        if (rows_received == band.height()) {
          m.mutable_frame_result()->clear_pixels();  // keep the totals, not a second copy
          last = std::move(*m.mutable_frame_result());
          break;
        }
      }
      if (bar) bar->Finish();
      const auto& f = last;
      out.frame.width = static_cast<int>(f.width());
      out.frame.height = static_cast<int>(f.height());
      out.frame.channels = static_cast<int>(f.channels());
      out.frame.pixels = std::move(pixels);
      out.frame.counters.samples = f.samples();
      out.frame.counters.samples_skipped = f.samples_skipped();
      out.frame.counters.cells_decoded = f.cells_decoded();
      out.frame.counters.cache_hits = f.cache_hits();
      out.frame.counters.rays_terminated = f.rays_terminated();
      out.frame.tiles = static_cast<int64_t>(render::SplitIntoTiles(req.width, req.height,
                                                                    static_cast<int>(tile[0]),
                                                                    static_cast<int>(tile[1]))
                                                 .size());
      out.workers.assign(f.workers().begin(), f.workers().end());
      out.master_seconds = f.seconds();
      out.background_tiles = f.background_tiles();
      out.totals = f;
      out.totals.clear_workers();
      out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    } else {
      // Open the volume; `seconds` counts everything after this point.
      std::unique_ptr<codec::ZcvFile> zcv;
      std::unique_ptr<volume::Volume> dense_volume;
      const bool is_zcv = EndsWith(ToLower(args->volume), ".zcv");
      if (is_zcv)
        zcv = codec::ZcvFile::Open(args->volume);
      else
        dense_volume = std::make_unique<volume::Volume>(args->flags.Read(args->volume));
      const auto t0 = std::chrono::steady_clock::now();
      std::unique_ptr<render::VolumeSource> source;
      if (is_zcv)
        source = std::make_unique<render::CompressedSource>(zcv->volume());
      else
        source = std::make_unique<render::DenseSource>(*dense_volume);
      req.tf = farm::ResolveTransferFunction(args->tf, *source, shade);
      const render::Scene scene(*source, req);
      render::FrameOptions fo;
      fo.tile_width = static_cast<int>(tile[0]);
      fo.tile_height = static_cast<int>(tile[1]);
      fo.threads = args->threads;
      const int64_t tiles = static_cast<int64_t>(
          render::SplitIntoTiles(req.width, req.height, fo.tile_width, fo.tile_height).size());
      ProgressBar bar("render", tiles, !args->json);
      fo.progress = [&bar](int64_t, int64_t) { bar.Advance(); };
      out.frame = render::RenderFrame(scene, fo);
      bar.Finish();
      out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (zcv) out.volume_sha256 = zcv->Sha256();
      out.affine = source->frame().affine();
      const auto src = zcv ? (zcv->info().has_orientation ? zcv->info().orientation_source
                                                          : volume::OrientationSource::kNone)
                           : (dense_volume->has_orientation ? dense_volume->orientation_source
                                                            : volume::OrientationSource::kNone);
      out.orientation_source = volume::OrientationSourceName(src);
    }
    const render::Frame& frame = out.frame;
    const double seconds = out.seconds;
    const bool is_zcv = !out.volume_sha256.empty();
    const std::string tf_json = args->master.empty() ? req.tf.ToJson() : args->tf;

    image::FloatImage img{frame.width, frame.height, frame.channels, std::move(out.frame.pixels)};
    nlohmann::json camera = {{"azimuth", args->azimuth},
                             {"elevation", args->elevation},
                             {"zoom", args->zoom},
                             {"perspective_fov", args->fov}};
    std::vector<std::pair<std::string, std::string>> meta = {
        {"zerocast:version", ZC_VERSION},
        {"zerocast:volume", args->volume},
        {"zerocast:camera", camera.dump()},
        {"zerocast:transfer_function", tf_json},
        {"zerocast:step", std::to_string(req.step)},
        {"zerocast:ert", std::to_string(req.ert)},
    };
    if (!out.volume_sha256.empty()) meta.emplace_back("zerocast:volume_sha256", out.volume_sha256);
    const std::string view = render::ViewName(req.camera);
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
    if (!args->master.empty()) meta.emplace_back("zerocast:master", args->master);
    image::WriteImage(args->output, img, meta);

    const auto& c = frame.counters;
    if (args->stats)
      std::fprintf(stderr,
                   "render: %.3f s, %d tiles, %llu samples, %llu skipped, %llu cells decoded, %llu "
                   "cache hits, "
                   "%llu rays terminated early\n",
                   seconds, static_cast<int>(frame.tiles),
                   static_cast<unsigned long long>(c.samples),
                   static_cast<unsigned long long>(c.samples_skipped),
                   static_cast<unsigned long long>(c.cells_decoded),
                   static_cast<unsigned long long>(c.cache_hits),
                   static_cast<unsigned long long>(c.rays_terminated));
    if (args->json) {
      nlohmann::json j = {{"seconds", seconds},
                          {"samples", c.samples},
                          {"samples_skipped", c.samples_skipped},
                          {"cells_decoded", c.cells_decoded},
                          {"cache_hits", c.cache_hits},
                          {"rays_terminated", c.rays_terminated},
                          {"bricks_assembled", c.bricks_assembled},
                          {"image", args->output},
                          {"width", req.width},
                          {"height", req.height},
                          {"tiles", frame.tiles},
                          {"volume", args->volume},
                          {"compressed", is_zcv}};
      if (!args->master.empty()) {
        j["master"] = args->master;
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
  });
}

}  // namespace zc::client
