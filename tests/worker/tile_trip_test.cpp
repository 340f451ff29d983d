// A tile's trip through a worker without a master: the parts a worker routes a tile through
// (JobScenes → VolumeCache → RenderPool → Outbox), each real, over a real connection.
#include <gtest/gtest.h>

#include <deque>
#include <string>

#include "common/farm/job_spec.h"
#include "common/net/framing.h"
#include "common/util/hash.h"
#include "master/volume_library.h"
#include "tests/support/net_test_util.h"
#include "tests/support/scratch.h"
#include "tests/support/zcv_fixtures.h"
#include "worker/job_scenes.h"

namespace zc::worker {
namespace {

namespace asio = net::asio;

TEST(TileTrip, ATileWaitsForItsVolumeThenItsPixelsLeaveOnTheConnection) {
  test::ScratchDir served, cached;
  const std::string path = test::WritePhantomZcv(served.File("v.zcv"));
  const std::string sha = Sha256FileHex(path);
  master::VolumeLibrary library(served.path().string());
  library.Scan();

  asio::io_context io;
  auto [worker_end, master_end] = net::testing::ConnectedPair(io);
  auto session = net::Session::Create(std::move(worker_end));
  session->Start([](net::Session&, proto::Envelope) {}, [](net::Session&, const std::string&) {});
  std::deque<proto::VolumeRequest> requests;
  std::string errors;
  const auto report = [&](uint64_t, proto::ErrorCode, const std::string& m) { errors += m; };
  const auto log = [](const std::string&) {};
  VolumeCache cache(
      cached.path().string(), uint64_t{1} << 30, 4096,
      [&](const proto::VolumeRequest& r) { requests.push_back(r); }, log);
  cache.Prepare();
  Outbox outbox(io);
  outbox.Connect(session, 1);
  RenderPool pool(1, outbox, report);
  Partitions partitions(
      io, cache, {}, report, [](const std::string&) {}, log);
  JobScenes scenes(
      cache, partitions, pool, report,
      [&](const proto::Envelope& e) { errors += e.error().message(); }, log);
  pool.Start();

  proto::TileAssignment tile;
  tile.set_job_id(1);
  tile.set_tile_index(3);
  tile.set_x0(8);
  tile.set_y0(0);
  tile.set_x1(16);
  tile.set_y1(8);
  tile.set_attempt(5);
  tile.set_volume_sha256(sha);
  proto::JobSubmit& job = *tile.mutable_request();
  job.set_volume("v");
  job.set_width(32);
  job.set_height(16);
  job.set_zoom(2);
  job.set_azimuth(30);
  job.set_step(0.5);
  job.set_ert(0.99);
  job.set_tile_width(8);
  job.set_tile_height(8);
  job.set_transfer_function_json(std::string(farm::kPresetPrefix) + "auto");
  scenes.OnTile(tile, 1);
  // Not cached: the tile waits and the volume is asked for.
  ASSERT_EQ(requests.size(), 1u);
  EXPECT_EQ(requests.front().sha256(), sha);
  bool cached_now = false;
  while (!requests.empty() && !cached_now) {
    const proto::VolumeRequest r = requests.front();
    requests.pop_front();
    library.Serve(r, 1024, [&](const proto::Envelope& e) {
      cached_now = cached_now || cache.OnChunk(e.volume_chunk());
      return true;
    });
  }
  ASSERT_TRUE(cached_now);
  scenes.Release(sha, 1);  // what the router does when the cache says so
  const proto::Envelope sent = net::testing::RunTask(io, net::ReadFrame(master_end));
  pool.Stop();
  EXPECT_EQ(errors, "");
  ASSERT_EQ(sent.tile_results().tiles_size(), 1);
  const proto::TileResult& result = sent.tile_results().tiles(0);
  EXPECT_EQ(result.job_id(), 1u);
  EXPECT_EQ(result.tile_index(), 3u);
  EXPECT_EQ(result.attempt(), 5u);
  EXPECT_GT(result.samples(), 0u);
  EXPECT_GE(result.setup_seconds(), 0.0);
  // The pixels are the renderer's for that tile, as a local render makes them.
  const auto file = codec::ZcvFile::Open(path);
  const render::CompressedSource source(file->volume());
  const render::Scene scene(source, farm::ToRenderRequest(job, source));
  render::TileWorker renderer(scene);
  std::vector<float> expected(8 * 8 * 3);
  renderer.RenderTile({8, 0, 16, 8}, expected.data());
  std::string bytes;
  farm::EncodePixels(expected, proto::PIXEL_FORMAT_FLOAT32, bytes);
  EXPECT_TRUE(result.pixels() == bytes);
  session->Abort("done");
  net::testing::RunUntil(io, [&] { return !session->accepting(); });
}

}  // namespace
}  // namespace zc::worker
