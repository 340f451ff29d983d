#include "bench/farm_sim_costs.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "bench/timing.h"
#include "common/codec/zcv_file.h"
#include "common/farm/job_spec.h"
#include "common/net/framing.h"
#include "common/util/check.h"
#include "common/util/parallel.h"

namespace zc::bench {
namespace {

proto::JobSubmit MakeJob(const SimulateArgs& a, int tile) {
  proto::JobSubmit job;
  job.set_volume("sim");
  job.set_width(static_cast<uint32_t>(a.width));
  job.set_height(static_cast<uint32_t>(a.height));
  job.set_azimuth(a.azimuth);
  job.set_elevation(a.elevation);
  job.set_zoom(a.zoom);
  job.set_transfer_function_json(std::string(farm::kPresetPrefix) + a.tf);
  job.set_step(a.step);
  job.set_ert(0.99);
  job.set_tile_width(static_cast<uint32_t>(tile));
  job.set_tile_height(static_cast<uint32_t>(tile));
  farm::ValidateJob(job);
  return job;
}

// One tile of an assignment as zerocast-master fills it (Assign), without the job's
// parameters.
proto::TileAssignment SampleAssignment(int tile) {
  proto::TileAssignment t;
  t.set_job_id(1);
  t.set_tile_index(12345);
  t.set_x0(100);
  t.set_y0(200);
  t.set_x1(100 + static_cast<uint32_t>(tile));
  t.set_y1(200 + static_cast<uint32_t>(tile));
  t.set_attempt(123456789);
  return t;
}

// The sizes of real assignment messages as zerocast-master encodes them (Assign): one batch of
// one and of two tiles without the job's parameters, and one whose first tile carries them.
void SetAssignmentBytes(const SimulateArgs& a, TileCosts& c) {
  const auto frame_bytes = [&](int tiles, bool first) {
    proto::Envelope e;
    auto* batch = e.mutable_tile_assignments();
    batch->set_result_batch(4);
    for (int i = 0; i < tiles; ++i) {
      auto* t = batch->add_tiles();
      *t = SampleAssignment(c.tile);
      if (first && i == 0) {
        t->set_volume_sha256(std::string(64, 'a'));
        *t->mutable_request() = MakeJob(a, c.tile);
      }
    }
    return net::EncodeFrame(e, net::kDefaultMaxFrame).size();
  };
  c.tile_bytes = frame_bytes(2, false) - frame_bytes(1, false);
  c.batch_bytes = frame_bytes(1, false) - c.tile_bytes;
  c.first_tile_extra_bytes = frame_bytes(1, true) - frame_bytes(1, false);
}

// The messages of one tile size, encoded and decoded by the real code and timed on this
// machine: the worker's packing of a result, the master's decoding and copying of it and its
// encoding of an assignment, and the sizes on the wire. Measured on every run (also when the
// tile costs are replayed), so they follow the current code and --pixels.
void MeasureMessages(const SimulateArgs& a, TileCosts& c, int channels) {
  const proto::PixelFormat format =
      a.pixels == "float" ? proto::PIXEL_FORMAT_FLOAT32 : proto::PIXEL_FORMAT_UINT8;
  const auto& r0 = c.rects.front();
  std::vector<float> px(static_cast<size_t>(r0.width()) * r0.height() * channels, 0.5f);
  proto::Envelope result;
  auto* tr = result.mutable_tile_result();
  tr->set_job_id(1);
  tr->set_tile_index(12345);
  tr->set_attempt(123456789);
  tr->set_samples(1 << 20);
  tr->set_busy_seconds(0.001);
  const int n = 2000;
  c.worker_pack_seconds =
      MedianSeconds(3,
                    [&] {
                      for (int i = 0; i < n; ++i) {
                        farm::EncodePixels(px, format, *tr->mutable_pixels());
                        DoNotOptimize(net::EncodeFrame(result, net::kDefaultMaxFrame));
                      }
                    }) /
      n;
  const net::FrameBytes frame = net::EncodeFrame(result, net::kDefaultMaxFrame);
  c.result_bytes = frame.size();
  std::vector<char> image(px.size() * sizeof(float) * 4);
  c.master_decode_seconds =
      MedianSeconds(
          3,
          [&] {
            for (int i = 0; i < n; ++i) {
              proto::Envelope e;
              ZC_CHECK(e.ParseFromArray(frame.data() + 4, static_cast<int>(frame.size() - 4)));
              std::memcpy(image.data() + (i % 4) * px.size() * sizeof(float),
                          e.tile_result().pixels().data(), e.tile_result().pixels().size());
            }
            DoNotOptimize(image[0]);
          }) /
      n;
  SetAssignmentBytes(a, c);
  proto::Envelope assign;
  *assign.mutable_tile_assignment() = SampleAssignment(c.tile);
  c.master_encode_seconds =
      MedianSeconds(3,
                    [&] {
                      for (int i = 0; i < n; ++i)
                        DoNotOptimize(net::EncodeFrame(assign, net::kDefaultMaxFrame));
                    }) /
      n;
}

TileCosts MeasureCosts(const SimulateArgs& a, const render::CompressedSource& source, int tile) {
  TileCosts c;
  c.tile = tile;
  const proto::JobSubmit job = MakeJob(a, tile);
  const render::RenderRequest req = farm::ToRenderRequest(job, source);
  std::unique_ptr<render::Scene> scene;
  c.cold_setup_seconds =
      MedianSeconds(3, [&] { scene = std::make_unique<render::Scene>(source, req); });
  // A worker's next job of the same volume and opacity (another angle) reuses the visibility.
  c.warm_setup_seconds = MedianSeconds(
      3, [&] { DoNotOptimize(render::Scene(source, req, scene->visibility()).delta()); });
  c.setup_seconds = a.cold_setup ? c.cold_setup_seconds : c.warm_setup_seconds;
  c.rects = render::SplitIntoTiles(a.width, a.height, tile, tile);
  c.background = render::BackgroundTiles(scene->camera(), scene->delta(), c.rects);
  // The master's work at submit, before the first tile goes out: the tile grid and the
  // background test, as zerocast-master does them.
  c.master_submit_seconds = MedianSeconds(3, [&] {
    const auto rects = render::SplitIntoTiles(a.width, a.height, tile, tile);
    DoNotOptimize(render::BackgroundTiles(scene->camera(), scene->delta(), rects).data());
  });
  c.per_pixel_background_seconds = MedianSeconds(3, [&] {
    DoNotOptimize(render::BackgroundTilesPerPixel(scene->camera(), scene->delta(), c.rects).data());
  });
  c.seconds.assign(c.rects.size(), 0.0);
  const int threads = std::max(1, a.measure_threads);
  std::vector<render::RenderThread> state(static_cast<size_t>(threads));  // as a worker's
  const int ch = scene->channels();
  for (int pass = 0; pass < 2; ++pass) {  // the first pass warms the caches, the second counts
    ParallelForWithThread(
        static_cast<int64_t>(c.rects.size()), threads,
        [&](int64_t i, int t) {
          if (c.background[static_cast<size_t>(i)]) return;  // no worker renders these
          const auto& r = c.rects[static_cast<size_t>(i)];
          std::vector<float> px(static_cast<size_t>(r.width()) * r.height() * ch);
          const auto t0 = std::chrono::steady_clock::now();
          state[static_cast<size_t>(t)].Worker(*scene).RenderTile(r, px.data());
          c.seconds[static_cast<size_t>(i)] =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        },
        16);
  }
  c.channels = ch;
  MeasureMessages(a, c, ch);
  return c;
}

nlohmann::json CostsToJson(const TileCosts& c) {
  nlohmann::json rects = nlohmann::json::array();
  for (const auto& r : c.rects) rects.push_back({r.x0, r.y0, r.x1, r.y1});
  return {{"tile", c.tile},
          {"rects", rects},
          {"seconds", c.seconds},
          {"background", c.background},
          {"setup_seconds", c.setup_seconds},
          {"cold_setup_seconds", c.cold_setup_seconds},
          {"warm_setup_seconds", c.warm_setup_seconds},
          {"channels", c.channels},
          {"master_submit_seconds", c.master_submit_seconds}};
}

TileCosts CostsFromJson(const nlohmann::json& j) {
  TileCosts c;
  c.tile = j.at("tile").get<int>();
  for (const auto& r : j.at("rects"))
    c.rects.push_back(
        {r.at(0).get<int>(), r.at(1).get<int>(), r.at(2).get<int>(), r.at(3).get<int>()});
  c.seconds = j.at("seconds").get<std::vector<double>>();
  c.background = j.at("background").get<std::vector<uint8_t>>();
  c.setup_seconds = j.at("setup_seconds").get<double>();
  c.cold_setup_seconds = j.at("cold_setup_seconds").get<double>();
  c.warm_setup_seconds = j.at("warm_setup_seconds").get<double>();
  c.master_submit_seconds = j.value("master_submit_seconds", 0.0);
  if (c.seconds.size() != c.rects.size() || c.background.size() != c.rects.size())
    throw Error("costs file: tile " + std::to_string(c.tile) + " has inconsistent lists");
  return c;
}

}  // namespace

std::vector<TileCosts> Costs(const SimulateArgs& a) {
  std::vector<TileCosts> all;
  if (!a.costs_in.empty()) {
    std::ifstream in(a.costs_in);
    if (!in) throw Error("cannot read " + a.costs_in);
    nlohmann::json j;
    try {
      in >> j;
    } catch (const nlohmann::json::exception& e) {
      throw Error(a.costs_in + ": not a costs file (" + e.what() + ")");
    }
    if (j.value("width", 0) != a.width || j.value("height", 0) != a.height)
      throw Error(a.costs_in + " was measured for another frame size");
    if (j.value("azimuth", 0.0) != a.azimuth || j.value("elevation", 0.0) != a.elevation ||
        j.value("zoom", 1.0) != a.zoom || j.value("step", 0.5) != a.step ||
        j.value("tf", std::string()) != a.tf)
      throw Error(a.costs_in + " was measured for another view (azimuth, elevation, zoom, step " +
                  "or --tf differ): pass the flags it was saved with");
    for (int tile : a.tiles) {
      bool found = false;
      for (const auto& t : j.at("tiles"))
        if (t.at("tile").get<int>() == tile) {
          all.push_back(CostsFromJson(t));
          MeasureMessages(a, all.back(), t.value("channels", 3));
          found = true;
        }
      if (!found) throw Error(a.costs_in + " has no costs for tile size " + std::to_string(tile));
    }
    return all;
  }
  const auto file = codec::ZcvFile::Open(a.volume);
  const render::CompressedSource source(file->volume());
  nlohmann::json saved{{"volume", a.volume},
                       {"width", a.width},
                       {"height", a.height},
                       {"azimuth", a.azimuth},
                       {"elevation", a.elevation},
                       {"zoom", a.zoom},
                       {"step", a.step},
                       {"tf", a.tf},
                       {"tiles", nlohmann::json::array()}};
  for (int tile : a.tiles) {
    all.push_back(MeasureCosts(a, source, tile));
    saved["tiles"].push_back(CostsToJson(all.back()));
  }
  if (!a.costs_out.empty()) {
    std::ofstream out(a.costs_out);
    out << saved.dump() << "\n";
    if (!out) throw Error("cannot write " + a.costs_out);
  }
  return all;
}

}  // namespace zc::bench
