#include "worker/partitions.h"

#include <gtest/gtest.h>

#include <deque>
#include <filesystem>
#include <string>
#include <vector>

#include "common/util/hash.h"
#include "tests/support/net_test_util.h"
#include "tests/support/scratch.h"
#include "tests/support/zcv_fixtures.h"

namespace zc::worker {
namespace {

namespace asio = net::asio;
namespace fs = std::filesystem;

// A worker's partitions over a real cache directory and, for members, a real cell server.
class PartitionsTest : public ::testing::Test {
 protected:
  PartitionsTest()
      : cache_(
            cached_.path().string(), uint64_t{1} << 30, 4096,
            [this](const proto::VolumeRequest& r) { requests_.push_back(r); },
            [](const std::string&) {}) {
    cache_.Prepare();
    const std::string made = test::WritePhantomZcv(cached_.File("made.zcv"), {40, 36, 32}, 1.0);
    sha_ = Sha256FileHex(made);
    fs::rename(made, cache_.PathOf(sha_));  // as a finished fetch leaves it
  }

  Partitions Make(redist::CellServer* server) {
    return Partitions(
        io_, cache_, {"", "w", 1, server},
        [this](uint64_t job, proto::ErrorCode, const std::string& m) {
          errors_ += std::to_string(job) + ": " + m + "\n";
        },
        [this](const std::string& sha) { ready_.push_back(sha); }, [](const std::string&) {});
  }

  // Part `index` of `count`, the cell servers at `peers`.
  proto::PartitionPlan Plan(uint32_t index, uint32_t count,
                            const std::vector<net::HostPort>& peers) const {
    proto::PartitionPlan plan;
    plan.set_job_id(7);
    plan.set_volume_sha256(sha_);
    plan.set_index(index);
    plan.set_count(count);
    for (const auto& p : peers) {
      auto* a = plan.add_peers();
      a->set_host(p.host);
      a->set_port(p.port);
    }
    return plan;
  }

  test::ScratchDir cached_;
  asio::io_context io_;
  std::deque<proto::VolumeRequest> requests_;
  VolumeCache cache_;
  std::string sha_, errors_;
  std::vector<std::string> ready_;
};

TEST_F(PartitionsTest, AMemberDecodesItsPartPublishesItAndSaysWhenReady) {
  redist::CellServer server({"127.0.0.1", 0}, "");
  Partitions partitions = Make(&server);
  const proto::PartitionPlan plan = Plan(0, 2, {server.address(), {"127.0.0.1", 1}});
  partitions.OnPlan(plan);  // a member starts on its part at once
  EXPECT_EQ(partitions.PlanOf(7)->index(), 0u);
  EXPECT_EQ(partitions.Prepare(plan), nullptr);  // still decoding
  ASSERT_TRUE(net::testing::RunUntil(io_, [&] { return !ready_.empty(); }));
  EXPECT_EQ(ready_, std::vector<std::string>{sha_});
  EXPECT_EQ(errors_, "");
  const auto part = partitions.Prepare(plan);
  ASSERT_NE(part, nullptr);
  ASSERT_NE(part->owned, nullptr);
  EXPECT_TRUE(part->owned->Owns(0));
  // Published: a peer gets the part's cells, the values a local decode gives.
  redist::CellClient client(server.address(), "", "peer");
  const uint64_t key = 5;
  std::vector<float> got(64), expected(64);
  client.Fetch(sha_, {0, 2}, {&key, 1}, 64, got.data());
  part->volume->file->volume().DecodeCellValues(0, 5, expected.data());
  EXPECT_EQ(got, expected);
  partitions.Forget(7);
  EXPECT_EQ(partitions.PlanOf(7), nullptr);
}

TEST_F(PartitionsTest, ARendererThatServesNothingHasItsSourceAtOnce) {
  Partitions partitions = Make(nullptr);
  const auto part = partitions.Prepare(Plan(2, 2, {{"127.0.0.1", 1}, {"127.0.0.1", 2}}));
  ASSERT_NE(part, nullptr);
  EXPECT_EQ(part->owned, nullptr);  // every cell comes from a peer
  EXPECT_NE(part->source, nullptr);
}

TEST_F(PartitionsTest, APlanItCannotFollowIsRefusedWithTheReason) {
  Partitions partitions = Make(nullptr);
  EXPECT_NE(test::ErrorOf([&] {
              partitions.Prepare(Plan(0, 2, {{"127.0.0.1", 1}}));
            }).find("malformed"),
            std::string::npos);
  partitions.OnPlan(Plan(0, 2, {{"127.0.0.1", 1}, {"127.0.0.1", 2}}));
  EXPECT_NE(errors_.find("7: asked to serve a part without a cell server"), std::string::npos)
      << errors_;
}

TEST_F(PartitionsTest, APlanWhoseVolumeIsMissingWaitsForItsFetch) {
  Partitions partitions = Make(nullptr);
  const std::string elsewhere = cached_.File("away.zcv");
  fs::rename(cache_.PathOf(sha_), elsewhere);
  const proto::PartitionPlan plan = Plan(2, 2, {{"127.0.0.1", 1}, {"127.0.0.1", 2}});
  EXPECT_EQ(partitions.Prepare(plan), nullptr);
  ASSERT_EQ(requests_.size(), 1u);  // the cache asks the master for it
  EXPECT_EQ(requests_.front().sha256(), sha_);
  cache_.AbandonFetches();
  fs::rename(elsewhere, cache_.PathOf(sha_));
  partitions.OnVolumeCached(sha_);  // the waiting plan goes on: its job's plan is known
  EXPECT_EQ(partitions.PlanOf(7)->count(), 2u);
  EXPECT_NE(partitions.Prepare(plan), nullptr);
}

}  // namespace
}  // namespace zc::worker
