#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "client/commands.h"
#include "client/volume_flags.h"
#include "common/codec/zcv_file.h"
#include "common/image/image_io.h"
#include "common/render/frame_renderer.h"
#include "common/render/presets.h"
#include "common/util/check.h"
#include "common/util/progress.h"
#include "common/util/strings.h"
#include "common/volume/io.h"

namespace zc::client {
namespace {

render::TransferFunction ResolveTransferFunction(const std::string& spec, const render::VolumeSource& src) {
  if (EndsWith(ToLower(spec), ".json")) return render::TransferFunction::Load(spec);
  render::VolumeStats stats{src.value_range().min, src.value_range().max, src.histogram()};
  return render::Preset(spec, stats);
}

}  // namespace

void RegisterRender(CLI::App& app) {
  struct Args {
    std::string volume, output, size = "512x512", tf = "auto", background = "0,0,0", tile = "16x16";
    double azimuth = 0, elevation = 0, zoom = 1, fov = 0, step = 0.5, ert = 0.99;
    bool shade = false, no_shade = false, alpha = false, stats = false, json = false, no_skip = false;
    int threads = 0;
    VolumeFlags flags;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("render", "Ray-cast a volume (.zcv or any readable input) to an image");
  cmd->add_option("VOLUME", args->volume, ".zcv file, or any input `compress` reads (rendered uncompressed)")
      ->required();
  cmd->add_option("-o,--output", args->output, "image: .png, .exr, .tif")->required();
  cmd->add_option("--size", args->size, "WxH pixels")->capture_default_str();
  cmd->add_option("--azimuth", args->azimuth, "degrees; 0 looks along +y")->capture_default_str();
  cmd->add_option("--elevation", args->elevation, "degrees in [-90, 90]; positive looks down")->capture_default_str();
  cmd->add_option("--zoom", args->zoom, "magnification")->capture_default_str();
  cmd->add_option("--perspective", args->fov, "perspective camera with this field of view (degrees)");
  cmd->add_option("--tf", args->tf, "transfer function: a preset (auto, ct-skin, ct-bone, mri) or a .json file")
      ->capture_default_str();
  cmd->add_option("--step", args->step, "sample spacing in units of the smallest voxel spacing")
      ->capture_default_str();
  cmd->add_option("--ert", args->ert, "early ray termination opacity (1 = never)")->capture_default_str();
  cmd->add_flag("--shade", args->shade, "Blinn-Phong shading");
  cmd->add_flag("--no-shade", args->no_shade, "no shading, even if the TF file asks for it");
  cmd->add_option("--background", args->background, "R,G,B in 0..1")->capture_default_str();
  cmd->add_flag("--alpha", args->alpha, "write RGBA with associated alpha, no background");
  cmd->add_option("--tile", args->tile, "tile size WxH")->capture_default_str();
  cmd->add_option("--threads", args->threads, "render threads (default: hardware threads)");
  cmd->add_flag("--no-skip", args->no_skip, "disable empty-space skipping (same image, slower)");
  cmd->add_flag("--stats", args->stats, "print render counters to stderr");
  cmd->add_flag("--json", args->json, "print one JSON object on stdout");
  args->flags.Add(cmd);
  cmd->callback([args] {
    if (args->shade && args->no_shade) throw Error("--shade and --no-shade contradict each other");
    const std::string out_lower = ToLower(args->output);
    if (!(EndsWith(out_lower, ".png") || EndsWith(out_lower, ".exr") || EndsWith(out_lower, ".tif") ||
          EndsWith(out_lower, ".tiff")))
      throw Error("--output '" + args->output + "': expected a .png, .exr or .tif file");
    render::RenderRequest req;
    const auto size = ParseSize(args->size, "--size");
    if (size[0] > 65536 || size[1] > 65536) throw Error("--size: at most 65536x65536");
    req.width = static_cast<int>(size[0]);
    req.height = static_cast<int>(size[1]);
    req.camera = {args->azimuth, args->elevation, args->zoom, args->fov};
    render::ValidateCameraParams(req.camera);
    req.step = args->step;
    req.ert = args->ert;
    const auto bg = ParseDouble3(args->background, "--background");
    req.background = {static_cast<float>(bg[0]), static_cast<float>(bg[1]), static_cast<float>(bg[2])};
    req.alpha = args->alpha;
    req.skipping = !args->no_skip;
    const auto tile = ParseSize(args->tile, "--tile");
    render::ValidateRequest(req);  // before the (possibly long) volume load

    // Open the volume; `seconds` counts everything after this point.
    std::unique_ptr<codec::ZcvFile> zcv;
    std::unique_ptr<volume::Volume> dense_volume;
    const bool is_zcv = EndsWith(ToLower(args->volume), ".zcv");
    if (is_zcv) zcv = codec::ZcvFile::Open(args->volume);
    else dense_volume = std::make_unique<volume::Volume>(volume::ReadVolume(args->volume, args->flags.ToRawOptions()));
    const auto t0 = std::chrono::steady_clock::now();
    std::unique_ptr<render::VolumeSource> source;
    if (is_zcv) source = std::make_unique<render::CompressedSource>(zcv->volume());
    else source = std::make_unique<render::DenseSource>(*dense_volume);
    req.tf = ResolveTransferFunction(args->tf, *source);
    auto shading = req.tf.shading();
    if (args->shade) shading.enabled = true;
    if (args->no_shade) shading.enabled = false;
    req.tf.set_shading(shading);
    const render::Scene scene(*source, req);
    render::FrameOptions fo;
    fo.tile_width = static_cast<int>(tile[0]);
    fo.tile_height = static_cast<int>(tile[1]);
    fo.threads = args->threads;
    const int64_t tiles = static_cast<int64_t>(
        render::SplitIntoTiles(req.width, req.height, fo.tile_width, fo.tile_height).size());
    ProgressBar bar("render", tiles, !args->json);
    fo.progress = [&bar](int64_t, int64_t) { bar.Advance(); };
    const render::Frame frame = render::RenderFrame(scene, fo);
    bar.Finish();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    image::FloatImage img{frame.width, frame.height, frame.channels, frame.pixels};
    nlohmann::json camera = {{"azimuth", args->azimuth}, {"elevation", args->elevation}, {"zoom", args->zoom},
                             {"perspective_fov", args->fov}};
    std::vector<std::pair<std::string, std::string>> meta = {
        {"zerocast:version", ZC_VERSION},
        {"zerocast:volume", args->volume},
        {"zerocast:camera", camera.dump()},
        {"zerocast:transfer_function", req.tf.ToJson()},
        {"zerocast:step", std::to_string(req.step)},
        {"zerocast:ert", std::to_string(req.ert)},
    };
    if (zcv) meta.emplace_back("zerocast:volume_sha256", zcv->Sha256());
    image::WriteImage(args->output, img, meta);

    const auto& c = frame.counters;
    if (args->stats)
      std::fprintf(stderr,
                   "render: %.3f s, %d tiles, %llu samples, %llu skipped, %llu cells decoded, %llu cache hits, "
                   "%llu rays terminated early\n",
                   seconds, static_cast<int>(frame.tiles), static_cast<unsigned long long>(c.samples),
                   static_cast<unsigned long long>(c.samples_skipped), static_cast<unsigned long long>(c.cells_decoded),
                   static_cast<unsigned long long>(c.cache_hits), static_cast<unsigned long long>(c.rays_terminated));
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
      std::printf("%s\n", j.dump(2).c_str());
    }
  });
}

}  // namespace zc::client
