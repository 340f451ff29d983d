#include "master/dispatcher.h"
#include "common/render/world_frame.h"

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>

#include "common/farm/job_spec.h"
#include "tests/support/net_test_util.h"

namespace zc::master {
namespace {

namespace asio = net::asio;
using net::tcp;

struct Sent {
  Peer* to;
  proto::Envelope message;
};

// Two one-thread workers on real (idle) connections, a job table and a scheduler; what the
// dispatcher sends is recorded instead of delivered.
class DispatcherTest : public ::testing::Test {
 protected:
  DispatcherTest()
      : scheduler_(FullWindows()),
        dispatcher_(scheduler_, peers_, jobs_, [this](Peer& p, const proto::Envelope& m) {
          sent_.push_back({&p, m});
        }) {
    for (const char* name : {"a", "b"}) {
      auto [mine, theirs] = net::testing::ConnectedPair(io_);
      sockets_.push_back(std::move(theirs));
      auto peer = std::make_unique<Peer>();
      peer->role = proto::ROLE_WORKER;
      peer->name = name;
      peer->session = net::Session::Create(std::move(mine));
      Peer& added = peers_.Add(std::move(peer));
      peers_.EnrolWorker(added, scheduler_.AddWorker(1));
      workers_.push_back(&added);
    }
  }

  static farm::SchedulerOptions FullWindows() {
    farm::SchedulerOptions options;
    options.tail_credits_per_thread = 0;  // the window stays 8 tiles per thread to the end
    return options;
  }

  Job& AddJob() {
    proto::JobSubmit r;
    r.set_volume("v");
    r.set_width(64);
    r.set_height(64);
    r.set_zoom(4);  // the volume fills the frame: no background tile
    r.set_step(0.5);
    r.set_ert(0.99);
    r.set_transfer_function_json(std::string(farm::kPresetPrefix) + "auto");
    r.set_tile_width(16);
    r.set_tile_height(16);
    VolumeEntry v;
    v.sha256 = "cafe";
    v.frame = render::WorldFrame({40, 36, 32}, volume::IndexAffine({1, 1, 1}));
    std::vector<uint8_t> background;
    Job& job = jobs_.Add(nullptr, r, v, {}, {}, background);
    scheduler_.AddJob(job.id, static_cast<uint32_t>(job.tiles.size()), &background);
    return job;
  }

  asio::io_context io_;
  std::vector<tcp::socket> sockets_;
  farm::TileScheduler scheduler_;
  PeerRegistry peers_;
  JobTable jobs_;
  std::vector<Sent> sent_;
  Dispatcher dispatcher_;
  std::vector<Peer*> workers_;
};

TEST_F(DispatcherTest, OneBatchPerWorkerAndTheJobsRequestWithItsFirstTileOnly) {
  Job& job = AddJob();
  ASSERT_EQ(job.tiles.size(), 16u);
  dispatcher_.Dispatch(Clock::now());
  ASSERT_EQ(sent_.size(), 2u);  // one message per worker
  std::set<uint32_t> tiles;
  for (const Sent& s : sent_) {
    ASSERT_TRUE(s.message.has_tile_assignments());
    const auto& batch = s.message.tile_assignments();
    EXPECT_EQ(batch.tiles_size(), 8);  // the credit window: 8 per thread
    EXPECT_GE(batch.result_batch(), 1u);
    for (int i = 0; i < batch.tiles_size(); ++i) {
      const auto& t = batch.tiles(i);
      EXPECT_EQ(t.has_request(), i == 0);
      EXPECT_EQ(t.volume_sha256(), i == 0 ? "cafe" : "");
      const auto& rect = job.tiles[t.tile_index()];
      EXPECT_EQ(t.x0(), static_cast<uint32_t>(rect.x0));
      EXPECT_EQ(t.y1(), static_cast<uint32_t>(rect.y1));
      EXPECT_TRUE(tiles.insert(t.tile_index()).second) << "tile " << t.tile_index() << " twice";
    }
  }
  EXPECT_EQ(tiles.size(), 16u);
  sent_.clear();
  dispatcher_.Dispatch(Clock::now());  // nobody has credit left
  EXPECT_TRUE(sent_.empty());
}

TEST_F(DispatcherTest, AnEndedJobsTilesAreRevokedAndItsWorkersToldToForgetIt) {
  const uint64_t first = AddJob().id;
  dispatcher_.Dispatch(Clock::now());
  sent_.clear();
  dispatcher_.EndJob(first);
  jobs_.End(first, JobState::kDone);
  const uint64_t second = AddJob().id;
  dispatcher_.Dispatch(Clock::now());
  std::map<Peer*, int> revoked;
  for (const Sent& s : sent_) {
    if (s.message.has_tile_revoke()) revoked[s.to] += s.message.tile_revoke().attempts_size();
    if (!s.message.has_tile_assignments()) continue;
    const auto& batch = s.message.tile_assignments();
    ASSERT_EQ(batch.ended_jobs_size(), 1);
    EXPECT_EQ(batch.ended_jobs(0), first);
    EXPECT_EQ(batch.tiles(0).job_id(), second);
    EXPECT_TRUE(batch.tiles(0).has_request());  // a new job: its request again
  }
  for (Peer* w : workers_) {
    EXPECT_EQ(revoked[w], 8) << w->name;
    EXPECT_EQ(w->tiles_revoked, 8u);
    EXPECT_TRUE(w->jobs_ended.empty());  // named in the batch
  }
}

TEST_F(DispatcherTest, DispatchingToOneWorkerServesNoOther) {
  AddJob();
  dispatcher_.Dispatch(Clock::now(), workers_[1]->worker_id);
  ASSERT_EQ(sent_.size(), 1u);
  EXPECT_EQ(sent_[0].to, workers_[1]);
}

}  // namespace
}  // namespace zc::master
