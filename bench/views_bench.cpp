// zerocast-bench views: the frames a user looks at, shaded against unshaded, over a turn of
// azimuths: per view the two frames of the same camera, each scene built once and the
// caches kept (as VTK's Render() after its first frame), interleaved in one process.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "bench/bench_commands.h"
#include "bench/timing.h"
#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/render/frame_renderer.h"
#include "common/render/presets.h"
#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::bench {

int RunViewsBench(const ViewsBenchArgs& a) {
  const volume::Volume vol = volume::ReadVolume(a.input, a.raw);
  std::unique_ptr<codec::ZcvFile> file;
  std::unique_ptr<render::VolumeSource> source;
  if (a.uncompressed) {
    source = std::make_unique<render::DenseSource>(vol);
  } else {
    codec::EncodeOptions o;
    o.target = a.target;
    file = codec::ZcvFile::FromBytes(codec::SerializeZcv(codec::Encode(vol, o)), a.input + ".zcv");
    source = std::make_unique<render::CompressedSource>(file->volume());
  }
  render::TransferFunction tf =
      EndsWith(ToLower(a.tf), ".json")
          ? render::TransferFunction::Load(a.tf)
          : render::Preset(
                a.tf, {source->value_range().min, source->value_range().max, source->histogram()});
  render::ShadingParams shaded = tf.shading(), unshaded = tf.shading();
  shaded.enabled = true;
  unshaded.enabled = false;

  nlohmann::json out;
  out["volume"] = a.input;
  out["source"] = a.uncompressed ? "uncompressed" : "compressed";
  out["target"] = a.target;
  out["width"] = a.width;
  out["height"] = a.height;
  out["step"] = a.step;
  out["zoom"] = a.zoom;
  out["perspective"] = a.perspective;
  out["threads"] = a.threads;
  out["repeats"] = a.repeats;
  std::vector<double> shaded_s, unshaded_s, ratios;
  // One set of per-thread caches for every view and both shadings: a user turning the head.
  std::vector<std::unique_ptr<render::RenderThread>> warm;
  nlohmann::json views = nlohmann::json::array();
  for (const double azimuth : a.azimuths) {
    render::RenderRequest req;
    req.width = a.width;
    req.height = a.height;
    req.step = a.step;
    req.camera = {azimuth, a.elevation, a.zoom, a.perspective};
    req.tf = tf;
    req.tf.set_shading(shaded);
    const render::Scene scene_shaded(*source, req);
    req.tf.set_shading(unshaded);
    const render::Scene scene_unshaded(*source, req, scene_shaded.visibility());
    render::FrameOptions o;
    o.threads = a.threads;
    o.tile_width = o.tile_height = a.tile;
    o.thread_state = &warm;
    const render::Frame first_shaded = render::RenderFrame(scene_shaded, o);
    const render::Frame first_unshaded = render::RenderFrame(scene_unshaded, o);
    const auto [t_s, t_u] =
        CompareInterleaved([&] { render::RenderFrame(scene_shaded, o); },
                           [&] { render::RenderFrame(scene_unshaded, o); }, a.repeats);
    shaded_s.push_back(t_s);
    unshaded_s.push_back(t_u);
    ratios.push_back(t_s / t_u);
    views.push_back({{"azimuth", azimuth},
                     {"shaded_seconds", t_s},
                     {"unshaded_seconds", t_u},
                     {"shaded_vs_unshaded", t_s / t_u},
                     {"samples_shaded", first_shaded.counters.samples},
                     {"samples_unshaded", first_unshaded.counters.samples}});
    std::fprintf(stderr, "azimuth %6.1f: shaded %.4f s, unshaded %.4f s, ratio %.3f\n", azimuth,
                 t_s, t_u, t_s / t_u);
  }
  out["views"] = views;
  out["shaded_seconds_median"] = Median(shaded_s);
  out["unshaded_seconds_median"] = Median(unshaded_s);
  out["shaded_vs_unshaded_median"] = Median(ratios);
  std::fprintf(stderr, "median over %zu views: shaded %.4f s, unshaded %.4f s, ratio %.3f\n",
               ratios.size(), Median(shaded_s), Median(unshaded_s), Median(ratios));
  if (a.json) std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

}  // namespace zc::bench
