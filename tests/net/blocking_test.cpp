#include "common/net/blocking.h"

#include <gtest/gtest.h>

#include <string>

#include "common/net/framing.h"
#include "common/util/check.h"
#include "tests/support/net_test_util.h"

namespace zc::net {
namespace {

using testing::ConnectedPair;

TEST(RunBlocking, ReturnsTheTasksResultAndRethrowsItsError) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  proto::Envelope beat;
  beat.mutable_heartbeat()->set_sent_unix_ms(7);
  RunBlocking(io, WriteFrame(a, beat));
  EXPECT_EQ(RunBlocking(io, ReadFrame(b)).heartbeat().sent_unix_ms(), 7);
  a.close();
  EXPECT_THROW(RunBlocking(io, ReadFrame(b)), ProtocolError);  // the peer hung up
}

TEST(RunBlocking, ATimeoutClosesTheSocketAndSaysSo) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  try {
    RunBlocking(io, ReadFrame(b), std::chrono::milliseconds(50), &b);  // a never writes
    FAIL() << "a read that cannot complete completed";
  } catch (const Timeout& e) {
    EXPECT_NE(std::string(e.what()).find("timed out after 50 ms"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(b.is_open());
}

}  // namespace
}  // namespace zc::net
