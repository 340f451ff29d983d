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
}

}  // namespace
}  // namespace zc::master
