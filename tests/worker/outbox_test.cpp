#include "worker/outbox.h"

#include <gtest/gtest.h>

#include <vector>

#include "tests/support/net_test_util.h"

namespace zc::worker {
namespace {

namespace asio = net::asio;

using namespace std::chrono_literals;

proto::TileResult Result(uint32_t tile) {
  proto::TileResult r;
  r.set_job_id(1);
  r.set_tile_index(tile);
  r.set_pixels(std::string(12, 'p'));
  return r;
}

// The outbox's connection to a master end that records every message it receives.
class OutboxTest : public ::testing::Test {
 protected:
  OutboxTest() : outbox_(io_) {
    auto [worker_end, master_end] = net::testing::ConnectedPair(io_);
    worker_ = net::Session::Create(std::move(worker_end));
    master_ = net::Session::Create(std::move(master_end));
    worker_->Start([](net::Session&, proto::Envelope) {}, [](net::Session&, const std::string&) {});
    master_->Start([this](net::Session&, proto::Envelope m) { received_.push_back(m); },
                   [](net::Session&, const std::string&) {});
    outbox_.Connect(worker_, 1);
  }
  ~OutboxTest() override {
    worker_->Abort("done");
    master_->Abort("done");
    net::testing::RunUntil(io_, [&] { return !worker_->accepting() && !master_->accepting(); });
  }
  // Runs the io thread's work for a while (what a flush posted, the bytes on the way).
  void Settle() {
    net::testing::RunUntil(
        io_, [] { return false; }, 100ms);
  }

  asio::io_context io_;
  std::shared_ptr<net::Session> worker_, master_;
  Outbox outbox_;
  std::vector<proto::Envelope> received_;
};

TEST_F(OutboxTest, ResultsWaitForAFullBatchUnlessTheQueueRunsLow) {
  outbox_.set_batch(3);
  outbox_.HandOver(Result(0), 1, false);
  outbox_.HandOver(Result(1), 1, false);
  Settle();
  EXPECT_TRUE(received_.empty());
  outbox_.HandOver(Result(2), 1, false);
  ASSERT_TRUE(net::testing::RunUntil(io_, [&] { return received_.size() == 1; }));
  ASSERT_EQ(received_[0].tile_results().tiles_size(), 3);  // one message for the batch
  EXPECT_EQ(received_[0].tile_results().tiles(2).tile_index(), 2u);
  outbox_.HandOver(Result(3), 1, true);  // few tiles left: at once
  ASSERT_TRUE(net::testing::RunUntil(io_, [&] { return received_.size() == 2; }));
  EXPECT_EQ(received_[1].tile_results().tiles_size(), 1);
}

TEST_F(OutboxTest, HeldResultsGoWhenAskedAndAnotherConnectionsResultsAreDropped) {
  outbox_.set_batch(8);
  outbox_.HandOver(Result(0), 1, false);
  outbox_.HandOver(Result(1), 0, false);  // rendered for a connection that is gone
  outbox_.FlushSoon();
  ASSERT_TRUE(net::testing::RunUntil(io_, [&] { return received_.size() == 1; }));
  ASSERT_EQ(received_[0].tile_results().tiles_size(), 1);
  EXPECT_EQ(received_[0].tile_results().tiles(0).tile_index(), 0u);
  outbox_.Disconnect();
  outbox_.HandOver(Result(2), 1, true);
  Settle();
  EXPECT_EQ(received_.size(), 1u);  // no connection: nothing goes out
}

}  // namespace
}  // namespace zc::worker
