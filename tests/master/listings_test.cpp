#include "master/listings.h"

#include <gtest/gtest.h>

#include "common/farm/job_spec.h"
#include "tests/support/net_test_util.h"
#include "tests/support/scratch.h"
#include "tests/support/zcv_fixtures.h"

namespace zc::master {
namespace {

namespace asio = net::asio;
using net::tcp;

// The keys docs/design.md §8 promises (and the ones scripts read) are there, with the state's
// values.
TEST(Listings, WorkersJobsAndVolumesCarryTheKeysClientsRead) {
  asio::io_context io;
  auto [mine, theirs] = net::testing::ConnectedPair(io);
  farm::TileScheduler scheduler;
  PeerRegistry peers;
  net::PeerIdentity identity;
  identity.role = proto::ROLE_WORKER;
  identity.hello.set_name("w1");
  identity.hello.set_threads(3);
  identity.hello.set_peer_port(7001);
  identity.hello.set_peer_host("10.1.1.1");
  auto worker = PeerFromHandshake(identity, "10.0.0.7:5000");
  worker->session = net::Session::Create(std::move(mine));
  worker->tiles_dropped = 2;
  Peer& w = peers.Add(std::move(worker));
  peers.EnrolWorker(w, scheduler.AddWorker(w.threads));
  MasterCounters counters;
  counters.io_threads = 4;
  counters.messages_handled = 17;
  const auto workers = ListWorkers(peers, scheduler, counters, Clock::now());
  EXPECT_EQ(workers.at("master").at("io_threads"), 4);
  EXPECT_EQ(workers.at("master").at("messages_handled"), 17);
  ASSERT_EQ(workers.at("workers").size(), 1u);
  const auto& one = workers["workers"][0];
  EXPECT_EQ(one.at("name"), "w1");
  EXPECT_EQ(one.at("threads"), 3);
  EXPECT_EQ(one.at("tiles_done"), 0);
  EXPECT_EQ(one.at("tiles_dropped"), 2);
  EXPECT_EQ(one.at("address"), "10.0.0.7:5000");
  EXPECT_EQ(one.at("cell_server"), "10.1.1.1:7001");
  for (const char* key :
       {"host", "tiles_late", "tiles_in_flight", "tiles_revoked", "jobs_held", "busy_seconds",
        "idle_seconds", "send_seconds", "setup_seconds", "volume_bytes_sent",
        "pixel_bytes_received", "measured_samples_per_second", "connected_seconds"})
    EXPECT_TRUE(one.contains(key)) << key;

  test::ScratchDir dir;
  test::WritePhantomZcv(dir.File("head.zcv"));
  VolumeLibrary library(dir.path().string());
  library.Scan();
  const auto volumes = ListVolumes(library);
  ASSERT_EQ(volumes.at("volumes").size(), 1u);
  EXPECT_EQ(volumes["volumes"][0].at("name"), "head.zcv");
  EXPECT_EQ(volumes["volumes"][0].at("sha256"), library.volumes()[0].sha256);

  JobTable jobs;
  proto::JobSubmit request;
  request.set_volume("head");
  request.set_width(16);
  request.set_height(16);
  request.set_zoom(1);
  request.set_step(0.5);
  request.set_ert(0.99);
  request.set_tile_width(8);
  request.set_tile_height(8);
  request.set_transfer_function_json(std::string(farm::kPresetPrefix) + "auto");
  std::vector<uint8_t> background;
  jobs.Add(&w, request, library.volumes()[0], {}, {}, background);
  const auto listed = ListJobs(jobs);
  ASSERT_EQ(listed.at("jobs").size(), 1u);
  EXPECT_EQ(listed["jobs"][0].at("volume"), "head.zcv");
  EXPECT_EQ(listed["jobs"][0].at("tiles_total"), 4);
  EXPECT_EQ(listed["jobs"][0].at("client"), "w1");
  EXPECT_TRUE(listed["jobs"][0].contains("id"));
  EXPECT_TRUE(listed["jobs"][0].contains("tiles_done"));
  EXPECT_EQ(listed["jobs"][0].at("state"), "queued");
  // The history shows only with `ended`.
  jobs.End(listed["jobs"][0].at("id").get<uint64_t>(), JobState::kCancelled, "cancelled by w1");
  EXPECT_EQ(ListJobs(jobs).at("jobs").size(), 0u);
  const auto all = ListJobs(jobs, true);
  ASSERT_EQ(all.at("jobs").size(), 1u);
  EXPECT_EQ(all["jobs"][0].at("state"), "cancelled");
}

// One job's JSON, for `jobs --json`, `job ID --json` and the HTTP API alike: the keys of the
// listing before the history (id, volume, tiles_done, tiles_total, client) and the record's.
TEST(Listings, AJobsJsonCarriesItsRecord) {
  JobRecord r;
  r.id = 7;
  r.state = JobState::kFailed;
  r.submitter = "alice@lab1";
  r.volume = "head.zcv";
  r.width = 512;
  r.height = 256;
  r.tiles_done = 100;
  r.tiles_total = 512;
  r.background_tiles = 60;
  r.submitted = WallClock::time_point(std::chrono::milliseconds(1766349667250));
  r.started = r.submitted + std::chrono::milliseconds(1500);
  r.seconds = 3.25;
  r.frame_seconds = 1.75;
  r.workers = {{"w1", 60}, {"w2", 40}};
  r.message = "worker w2: out of memory";
  const nlohmann::json j = JobJson(r);
  EXPECT_EQ(j.at("id"), 7);
  EXPECT_EQ(j.at("state"), "failed");
  EXPECT_EQ(j.at("client"), "alice@lab1");
  EXPECT_EQ(j.at("volume"), "head.zcv");
  EXPECT_EQ(j.at("width"), 512);
  EXPECT_EQ(j.at("height"), 256);
  EXPECT_EQ(j.at("tiles_done"), 100);
  EXPECT_EQ(j.at("tiles_total"), 512);
  EXPECT_EQ(j.at("background_tiles"), 60);
  EXPECT_EQ(j.at("submitted_at"), "2025-12-21T20:41:07.250Z");
  EXPECT_EQ(j.at("started_at"), "2025-12-21T20:41:08.750Z");
  EXPECT_TRUE(j.at("ended_at").is_null());
  EXPECT_EQ(j.at("seconds"), 3.25);
  EXPECT_EQ(j.at("frame_seconds"), 1.75);
  ASSERT_EQ(j.at("workers").size(), 2u);
  EXPECT_EQ(j["workers"][1].at("name"), "w2");
  EXPECT_EQ(j["workers"][1].at("tiles"), 40);
  EXPECT_EQ(j.at("message"), "worker w2: out of memory");
}

}  // namespace
}  // namespace zc::master
