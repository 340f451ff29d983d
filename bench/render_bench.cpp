// zerocast-bench render / sweep: renderer speed ratios in one run, and the accuracy/speed trade
// (target ratio × step → volume PSNR and face ratio, shaded and unshaded image PSNR and
// foreground SSIM, and time).
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "bench/bench_commands.h"
#include "bench/timing.h"
#include "common/codec/decode.h"
#include "common/codec/zcv_file.h"
#include "common/image/metrics.h"
#include "common/render/frame_renderer.h"
#include "common/render/presets.h"
#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::bench {
namespace {

std::unique_ptr<codec::ZcvFile> EncodeInMemory(const volume::Volume& v, double target,
                                               bool predict = true) {
  codec::EncodeOptions o;
  o.target = target;
  o.predict = predict;
  return codec::ZcvFile::FromBytes(codec::SerializeZcv(codec::Encode(v, o)), v.source + ".zcv");
}

render::TransferFunction ResolveTf(const std::string& spec, const render::VolumeSource& src,
                                   bool shade) {
  render::TransferFunction tf =
      EndsWith(ToLower(spec), ".json")
          ? render::TransferFunction::Load(spec)
          : render::Preset(spec, {src.value_range().min, src.value_range().max, src.histogram()});
  auto s = tf.shading();
  if (shade) s.enabled = true;
  tf.set_shading(s);
  return tf;
}

render::Frame RenderOnce(const render::VolumeSource& src, const render::RenderRequest& req,
                         int threads, int tile,
                         std::vector<std::unique_ptr<render::RenderThread>>* warm = nullptr) {
  const render::Scene scene(src, req);
  render::FrameOptions o;
  o.threads = threads;
  o.tile_width = o.tile_height = tile;
  o.thread_state = warm;
  return render::RenderFrame(scene, o);
}

// The measurements of `zerocast-bench render`, each a pair of frames (a = the thing measured,
// b = its baseline) timed interleaved, written into one JSON object.
class RenderBench {
 public:
  RenderBench(const RenderBenchArgs& a, const volume::Volume& vol, const codec::ZcvFile& file)
      : a_(a), file_(file), dense_(vol), compressed_(file.volume()) {
    out_["volume"] = a.input;
    out_["dims"] = {vol.dims[0], vol.dims[1], vol.dims[2]};
    out_["target"] = a.target;
    out_["predictor"] = a.predict ? "lifting" : "none";
    out_["compressed_bytes"] = file.file_size();
    out_["threads"] = a.threads;
    req_.width = a.width;
    req_.height = a.height;
    req_.step = a.step;
    req_.camera = {a.azimuth, a.elevation, 1, 0};
    req_.tf = ResolveTf(a.tf, compressed_, a.shade);
    req_.cell_cache_bytes = a.cell_cache_mib << 20;
    out_["cell_cache_mib"] = a.cell_cache_mib;
    out_["width"] = a.width;
    out_["height"] = a.height;
    out_["step"] = a.step;
  }

  // Fresh frames (new scene, new caches) of the compressed and the uncompressed volume; the
  // lossy volume's samples differ (its noise and coarser coded ranges make more cells
  // visible), so the ratio per sample is the source's own cost.
  void Fresh() {
    auto [fc, fd] =
        Pair("compressed_vs_uncompressed", compressed_, req_, a_.threads, dense_, req_, a_.threads);
    fresh_samples_ = {fc.counters.samples, fd.counters.samples};
    auto& j = out_["compressed_vs_uncompressed"];
    j["identical_pixels"] = fc.pixels == fd.pixels;
    PerSample(j, j["seconds_a"], j["seconds_b"], fc.counters.samples, fd.counters.samples);
    j["image_psnr_db"] = image::ImagePsnr(fc.pixels, fd.pixels);
  }

  // Steady state, as on a farm worker: decoded-cell caches kept from frame to frame.
  void Warm() {
    std::vector<std::unique_ptr<render::RenderThread>> warm_c, warm_d;
    RenderOnce(compressed_, req_, a_.threads, a_.tile, &warm_c);
    RenderOnce(dense_, req_, a_.threads, a_.tile, &warm_d);
    render::Frame last;
    const auto [t_c, t_d] = CompareInterleaved(
        [&] { last = RenderOnce(compressed_, req_, a_.threads, a_.tile, &warm_c); },
        [&] { RenderOnce(dense_, req_, a_.threads, a_.tile, &warm_d); }, a_.repeats);
    auto& j = out_["compressed_vs_uncompressed_warm"];
    j = {{"seconds_a", t_c}, {"seconds_b", t_d}, {"ratio", t_c / t_d}};
    j["cells_decoded_a"] = last.counters.cells_decoded;  // the last warm frame's
    PerSample(j, t_c, t_d, fresh_samples_[0], fresh_samples_[1]);
    std::fprintf(stderr, "%-34s %8.3f s vs %8.3f s  ratio %.3f\n",
                 "compressed_vs_uncompressed_warm", t_c, t_d, t_c / t_d);
  }

  // A worker's next frame of the same transfer function: caches kept and the scene (baked TF,
  // visibility) built once, so only the rendering is timed (as VTK's Render() after its first
  // frame). The scene's own cost is reported beside it. Against the uncompressed volume, and
  // against the lossy volume itself decoded and held uncompressed (the same voxel values, so
  // what remains is the source's own cost, with the extra samples its coded cell ranges do
  // not skip).
  void SceneReused() {
    SceneReusedAgainst("compressed_vs_uncompressed_scene_reused", dense_);
    const volume::Volume decoded = codec::DecodeToVolume(file_.volume());
    const render::DenseSource decoded_source(decoded);
    SceneReusedAgainst("compressed_vs_decoded_scene_reused", decoded_source);
  }

  // What skipping, early termination and a second thread each save.
  void Switches() {
    auto no_skip = req_;
    no_skip.skipping = false;
    Pair("skipping_on_vs_off", compressed_, req_, a_.threads, compressed_, no_skip, a_.threads);
    auto no_ert = req_;
    no_ert.ert = 1.0;
    Pair("ert_on_vs_off", compressed_, req_, a_.threads, compressed_, no_ert, a_.threads);
    Pair("two_threads_vs_one", compressed_, req_, 2, compressed_, req_, 1);
  }

  // Cells decoded against the cells holding a visible sample (the work a scene needs).
  void Cells() {
    auto tracked = req_;
    tracked.track_visible_cells = true;
    const render::Frame ft = RenderOnce(compressed_, tracked, a_.threads, a_.tile);
    out_["cells_decoded"] = ft.counters.cells_decoded;
    out_["cells_with_visible_samples"] = ft.cells_with_visible_samples;
    out_["cells_decoded_per_visible_cell"] =
        static_cast<double>(ft.counters.cells_decoded) /
        static_cast<double>(std::max<uint64_t>(1, ft.cells_with_visible_samples));
    out_["samples"] = ft.counters.samples;
    out_["samples_skipped"] = ft.counters.samples_skipped;
    std::fprintf(stderr, "cells decoded %llu for %llu cells holding a visible sample: %.3f x\n",
                 static_cast<unsigned long long>(ft.counters.cells_decoded),
                 static_cast<unsigned long long>(ft.cells_with_visible_samples),
                 out_["cells_decoded_per_visible_cell"].get<double>());
  }

  const nlohmann::json& json() const { return out_; }

 private:
  std::pair<render::Frame, render::Frame> Pair(const char* name, const render::VolumeSource& sa,
                                               const render::RenderRequest& ra, int ta,
                                               const render::VolumeSource& sb,
                                               const render::RenderRequest& rb, int tb) {
    render::Frame fa, fb;
    const auto [t_a, t_b] =
        CompareInterleaved([&] { fa = RenderOnce(sa, ra, ta, a_.tile); },
                           [&] { fb = RenderOnce(sb, rb, tb, a_.tile); }, a_.repeats);
    out_[name] = {
        {"seconds_a", t_a},
        {"seconds_b", t_b},
        {"ratio", t_a / t_b},
        {"samples_a", fa.counters.samples},
        {"samples_b", fb.counters.samples},
        {"ns_per_sample_a",
         t_a * ta / static_cast<double>(std::max<uint64_t>(1, fa.counters.samples)) * 1e9},
        {"ns_per_sample_b",
         t_b * tb / static_cast<double>(std::max<uint64_t>(1, fb.counters.samples)) * 1e9}};
    std::fprintf(stderr, "%-34s %8.3f s vs %8.3f s  ratio %.3f\n", name, t_a, t_b, t_a / t_b);
    return {std::move(fa), std::move(fb)};
  }

  void PerSample(nlohmann::json& j, double t_c, double t_d, uint64_t samples_c,
                 uint64_t samples_d) const {
    const double c = static_cast<double>(std::max<uint64_t>(1, samples_c)),
                 d = static_cast<double>(std::max<uint64_t>(1, samples_d));
    j["samples_a"] = samples_c;
    j["samples_b"] = samples_d;
    j["ns_per_sample_a"] = t_c * a_.threads / c * 1e9;
    j["ns_per_sample_b"] = t_d * a_.threads / d * 1e9;
    j["ratio_per_sample"] = (t_c / c) / (t_d / d);
  }

  void SceneReusedAgainst(const char* name, const render::VolumeSource& base) {
    std::unique_ptr<render::Scene> sc, sd;
    const double scene_c =
        MedianSeconds(3, [&] { sc = std::make_unique<render::Scene>(compressed_, req_); });
    const double scene_d =
        MedianSeconds(3, [&] { sd = std::make_unique<render::Scene>(base, req_); });
    std::vector<std::unique_ptr<render::RenderThread>> warm_c, warm_d;
    const auto frame = [&](const render::Scene& scene, auto* warm) {
      render::FrameOptions o;
      o.threads = a_.threads;
      o.tile_width = o.tile_height = a_.tile;
      o.thread_state = warm;
      return render::RenderFrame(scene, o);
    };
    const render::Frame first_c = frame(*sc, &warm_c), first_d = frame(*sd, &warm_d);
    render::Frame last;
    const auto [t_c, t_d] = CompareInterleaved([&] { last = frame(*sc, &warm_c); },
                                               [&] { frame(*sd, &warm_d); }, a_.repeats);
    auto& j = out_[name];
    j = {{"seconds_a", t_c},           {"seconds_b", t_d},
         {"ratio", t_c / t_d},         {"scene_seconds_a", scene_c},
         {"scene_seconds_b", scene_d}, {"cells_decoded_a", last.counters.cells_decoded}};
    PerSample(j, t_c, t_d, first_c.counters.samples, first_d.counters.samples);
    std::fprintf(stderr, "%-34s %8.3f s vs %8.3f s  ratio %.3f (scene %.3f s / %.3f s)\n", name,
                 t_c, t_d, t_c / t_d, scene_c, scene_d);
  }

  const RenderBenchArgs& a_;
  const codec::ZcvFile& file_;
  const render::DenseSource dense_;
  const render::CompressedSource compressed_;
  render::RenderRequest req_;
  nlohmann::json out_;
  std::array<uint64_t, 2> fresh_samples_{};
};

}  // namespace

int RunRenderBench(const RenderBenchArgs& a) {
  const volume::Volume vol = volume::ReadVolume(a.input, a.raw);
  const auto file = EncodeInMemory(vol, a.target, a.predict);
  RenderBench bench(a, vol, *file);
  bench.Fresh();
  bench.Warm();
  bench.SceneReused();
  bench.Switches();
  bench.Cells();
  if (a.json) std::printf("%s\n", bench.json().dump(2).c_str());
  return 0;
}

int RunSweep(const SweepArgs& a) {
  const volume::Volume vol = volume::ReadVolume(a.input, a.raw);
  const render::DenseSource dense(vol);
  // Per view and shading: the reference (uncompressed, step 0.25, no early termination) and
  // its foreground.
  struct Look {
    double azimuth;
    bool shade;
    render::RenderRequest request;
    render::Frame reference;
    std::vector<uint8_t> foreground;
    std::map<double, render::Frame> uncompressed;  // at each step: what compression changes
  };
  std::vector<Look> looks;
  for (bool shade : {false, true})
    for (double azimuth : a.azimuths) {
      Look l{azimuth, shade, {}, {}, {}, {}};
      l.request.width = a.width;
      l.request.height = a.height;
      l.request.camera = {azimuth, a.elevation, 1, 0};
      l.request.tf = ResolveTf(a.tf, dense, shade);
      auto ref = l.request;
      ref.step = 0.25;
      ref.ert = 1.0;
      l.reference = RenderOnce(dense, ref, a.threads, 16);
      l.foreground =
          image::ForegroundMask(l.reference.pixels, a.width, a.height, l.reference.channels);
      for (double step : a.steps) {
        auto r = l.request;
        r.step = step;
        l.uncompressed[step] = RenderOnce(dense, r, a.threads, 16);
      }
      looks.push_back(std::move(l));
    }
  const double threshold = render::ForegroundThreshold(
      {dense.value_range().min, dense.value_range().max, dense.histogram()});
  std::ofstream csv(a.csv);
  if (!csv) throw Error("cannot write '" + a.csv + "'");
  csv << "target,step,compressed_bytes,ratio,volume_psnr_db,face_ratio_x,face_ratio_y,"
         "face_ratio_z,render_seconds,render_seconds_shaded,image_psnr_db,image_ssim,"
         "image_psnr_shaded_db,image_ssim_shaded,image_psnr_vs_same_step_db,"
         "image_ssim_vs_same_step,image_psnr_shaded_vs_same_step_db,"
         "image_ssim_shaded_vs_same_step\n";
  auto num = [](double x) { return std::isfinite(x) ? std::to_string(x) : std::string("inf"); };
  for (double target : a.targets) {
    const auto file = EncodeInMemory(vol, target, a.predict);
    const render::CompressedSource src(file->volume());
    const auto faces = codec::FaceRatio(vol, codec::DecodeToVolume(file->volume()), threshold);
    const double ratio =
        static_cast<double>(vol.ByteSize()) / static_cast<double>(file->file_size());
    for (double step : a.steps) {
      // Worst view per shading; time of the first view, median of the repeats.
      double psnr[2] = {INFINITY, INFINITY}, ssim[2] = {1, 1}, seconds[2] = {0, 0};
      double psnr_same[2] = {INFINITY, INFINITY}, ssim_same[2] = {1, 1};
      for (const Look& l : looks) {
        auto r = l.request;
        r.step = step;
        render::Frame f;
        std::vector<double> times;
        const bool timed = l.azimuth == a.azimuths.front();
        for (int i = 0; i < (timed ? a.repeats : 1); ++i)
          times.push_back(Seconds([&] { f = RenderOnce(src, r, a.threads, 16); }));
        if (timed) seconds[l.shade] = Median(times);
        psnr[l.shade] = std::min(psnr[l.shade], image::ImagePsnr(f.pixels, l.reference.pixels));
        ssim[l.shade] =
            std::min(ssim[l.shade], image::ForegroundSsim(f.pixels, l.reference.pixels, a.width,
                                                          a.height, f.channels, l.foreground));
        const render::Frame& same = l.uncompressed.at(step);
        psnr_same[l.shade] = std::min(psnr_same[l.shade], image::ImagePsnr(f.pixels, same.pixels));
        ssim_same[l.shade] =
            std::min(ssim_same[l.shade], image::ForegroundSsim(f.pixels, same.pixels, a.width,
                                                               a.height, f.channels, l.foreground));
      }
      csv << target << "," << step << "," << file->file_size() << "," << ratio << ","
          << num(file->info().psnr_db) << "," << faces[0] << "," << faces[1] << "," << faces[2]
          << "," << seconds[0] << "," << seconds[1] << "," << num(psnr[0]) << "," << ssim[0] << ","
          << num(psnr[1]) << "," << ssim[1] << "," << num(psnr_same[0]) << "," << ssim_same[0]
          << "," << num(psnr_same[1]) << "," << ssim_same[1] << "\n";
      std::fprintf(stderr,
                   "target %6.2f%% step %-5g: %8llu bytes, volume %6.2f dB, faces %.3f/%.3f/%.3f; "
                   "unshaded %.3f s %6.2f dB SSIM %.4f; shaded %.3f s %6.2f dB SSIM %.4f (vs the "
                   "same step uncompressed %.4f)\n",
                   target * 100, step, static_cast<unsigned long long>(file->file_size()),
                   file->info().psnr_db, faces[0], faces[1], faces[2], seconds[0], psnr[0], ssim[0],
                   seconds[1], psnr[1], ssim[1], ssim_same[1]);
    }
  }
  return 0;
}

}  // namespace zc::bench
