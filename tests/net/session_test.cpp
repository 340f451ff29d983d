#include "common/net/session.h"

#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <vector>

#include "tests/support/net_test_util.h"

namespace zc::net {
namespace {

using testing::ConnectedPair;
using testing::RunUntil;
using namespace std::chrono_literals;

proto::Envelope Beat(int64_t i) {
  proto::Envelope envelope;
  envelope.mutable_heartbeat()->set_sent_unix_ms(i);
  return envelope;
}

proto::Envelope Chunk(size_t bytes) {
  proto::Envelope envelope;
  envelope.mutable_volume_chunk()->set_data(std::string(bytes, 'v'));
  return envelope;
}

// Records what a session reports.
struct Observer {
  std::vector<int64_t> beats;
  int closes = 0;
  std::string reason;
  Session::MessageHandler OnMessage() {
    return [this](Session&, proto::Envelope m) { beats.push_back(m.heartbeat().sent_unix_ms()); };
  }
  Session::CloseHandler OnClose() {
    return [this](Session&, const std::string& why) {
      ++closes;
      reason = why;
    };
  }
};

SessionOptions Quiet() {
  SessionOptions options;
  options.log_peer_failures = false;
  return options;
}

TEST(Session, ThousandMessagesEchoedInOrder) {
  asio::io_context io;
  auto [a_socket, b_socket] = ConnectedPair(io);
  auto a = Session::Create(std::move(a_socket));
  auto b = Session::Create(std::move(b_socket));
  Observer at_a, at_b;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  b->Start(
      [&](Session& self, proto::Envelope m) {
        at_b.beats.push_back(m.heartbeat().sent_unix_ms());
        EXPECT_TRUE(self.Deliver(m));  // echo
      },
      at_b.OnClose());
  constexpr int kCount = 1000;
  for (int i = 0; i < kCount; ++i) ASSERT_TRUE(a->Deliver(Beat(i))) << i;
  ASSERT_TRUE(RunUntil(io, [&] { return at_a.beats.size() == kCount; }));
  std::vector<int64_t> expected(kCount);
  for (int i = 0; i < kCount; ++i) expected[i] = i;
  EXPECT_EQ(at_b.beats, expected);
  EXPECT_EQ(at_a.beats, expected);

  a->Close();
  ASSERT_TRUE(RunUntil(io, [&] { return at_a.closes == 1 && at_b.closes == 1; }));
  EXPECT_EQ(at_a.reason, "closed locally");
  EXPECT_NE(at_b.reason.find("closed by peer"), std::string::npos) << at_b.reason;
}

TEST(Session, DeliverFromManyThreads) {
  asio::io_context io;
  auto [a_socket, b_socket] = ConnectedPair(io);
  auto a = Session::Create(std::move(a_socket), Quiet());
  auto b = Session::Create(std::move(b_socket), Quiet());
  Observer at_a, at_b;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  b->Start(at_b.OnMessage(), at_b.OnClose());
  constexpr int kThreads = 4, kEach = 250;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&a, t] {
      for (int i = 0; i < kEach; ++i) EXPECT_TRUE(a->Deliver(Beat(t * 1000 + i)));
    });
  }
  ASSERT_TRUE(RunUntil(io, [&] { return at_b.beats.size() == kThreads * kEach; }));
  for (auto& thread : threads) thread.join();
  std::vector<int> next(kThreads, 0);  // each thread's messages arrive in its order
  for (const int64_t beat : at_b.beats) {
    const auto t = static_cast<size_t>(beat / 1000);
    ASSERT_LT(t, next.size());
    EXPECT_EQ(beat % 1000, next[t]++);
  }
  a->Close();
  ASSERT_TRUE(RunUntil(io, [&] { return at_a.closes == 1 && at_b.closes == 1; }));
}

TEST(Session, CloseFlushesWhatIsQueued) {
  asio::io_context io;
  auto [a_socket, b_socket] = ConnectedPair(io);
  auto a = Session::Create(std::move(a_socket), Quiet());
  auto b = Session::Create(std::move(b_socket), Quiet());
  Observer at_a, at_b;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  b->Start(at_b.OnMessage(), at_b.OnClose());
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(a->Deliver(Beat(i)));
  ASSERT_TRUE(a->Deliver(Chunk(3 << 20)));
  a->Close();
  EXPECT_FALSE(a->Deliver(Beat(99)));
  ASSERT_TRUE(RunUntil(io, [&] { return at_a.closes == 1 && at_b.closes == 1; }));
  ASSERT_EQ(at_b.beats.size(), 51u);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(at_b.beats[i], i);
  EXPECT_EQ(at_a.reason, "closed locally");
}

TEST(Session, BoundedQueueReportsFull) {
  asio::io_context io;  // not run: nothing leaves the queue
  auto [a_socket, b_socket] = ConnectedPair(io);
  SessionOptions options = Quiet();
  options.max_queued_frames = 3;
  options.max_queued_bytes = 1000;
  auto a = Session::Create(std::move(a_socket), options);
  EXPECT_TRUE(a->Deliver(Beat(1)));
  EXPECT_TRUE(a->Deliver(Beat(2)));
  EXPECT_TRUE(a->Deliver(Beat(3)));
  EXPECT_FALSE(a->Deliver(Beat(4)));
  EXPECT_EQ(a->queued_frames(), 3u);

  auto [c_socket, d_socket] = ConnectedPair(io);
  auto c = Session::Create(std::move(c_socket), options);
  EXPECT_TRUE(c->Deliver(Chunk(5000)));  // an empty queue takes any one frame
  EXPECT_FALSE(c->Deliver(Beat(1)));     // over the byte bound now
}

TEST(Session, SlowPeerFillsTheQueue) {
  asio::io_context io;
  auto [a_socket, peer] = ConnectedPair(io);  // the peer never reads
  SessionOptions options = Quiet();
  options.max_queued_bytes = 4 << 20;
  auto a = Session::Create(std::move(a_socket), options);
  Observer at_a;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  int delivered = 0;
  while (delivered < 2000 && a->Deliver(Chunk(256 << 10))) {
    ++delivered;
    RunUntil(
        io, [] { return false; }, 2ms);  // let the writer fill the kernel buffers
  }
  EXPECT_LT(delivered, 2000) << "Deliver never reported a full queue";
  a->Abort("peer too slow");
  ASSERT_TRUE(RunUntil(io, [&] { return at_a.closes == 1; }));
  EXPECT_EQ(at_a.reason, "peer too slow");
  EXPECT_EQ(a->queued_frames(), 0u);
}

TEST(Session, OnCloseExactlyOnceWhenPeerDisconnects) {
  asio::io_context io;
  auto [a_socket, peer] = ConnectedPair(io);
  auto a = Session::Create(std::move(a_socket));  // logs the close to stderr, once
  Observer at_a;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  peer.close();
  ASSERT_TRUE(RunUntil(io, [&] { return at_a.closes > 0; }));
  EXPECT_NE(at_a.reason.find("closed by peer"), std::string::npos) << at_a.reason;
  EXPECT_FALSE(a->accepting());
  EXPECT_FALSE(a->Deliver(Beat(1)));
  a->Close();
  a->Abort("again");
  RunUntil(
      io, [] { return false; }, 50ms);
  EXPECT_EQ(at_a.closes, 1);
}

TEST(Session, OversizeFrameClosesTheSession) {
  asio::io_context io;
  auto [a_socket, peer] = ConnectedPair(io);
  SessionOptions options = Quiet();
  options.max_frame = 1024;
  auto a = Session::Create(std::move(a_socket), options);
  Observer at_a;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  asio::write(peer, asio::buffer(std::string("\xff\xff\xff\xff", 4)));
  ASSERT_TRUE(RunUntil(io, [&] { return at_a.closes > 0; }));
  EXPECT_NE(at_a.reason.find("exceeds"), std::string::npos) << at_a.reason;
  RunUntil(
      io, [] { return false; }, 20ms);
  EXPECT_EQ(at_a.closes, 1);
}

TEST(Session, BadMessageClosesTheSession) {
  asio::io_context io;
  auto [a_socket, peer] = ConnectedPair(io);
  auto a = Session::Create(std::move(a_socket), Quiet());
  Observer at_a;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  asio::write(peer, asio::buffer(std::string("\0\0\0\x05\xff\xff\xff\xff\xff", 9)));
  ASSERT_TRUE(RunUntil(io, [&] { return at_a.closes > 0; }));
  EXPECT_NE(at_a.reason.find("not a valid Envelope"), std::string::npos) << at_a.reason;
}

TEST(Session, HandlerExceptionClosesTheSession) {
  asio::io_context io;
  auto [a_socket, b_socket] = ConnectedPair(io);
  auto a = Session::Create(std::move(a_socket), Quiet());
  auto b = Session::Create(std::move(b_socket), Quiet());
  Observer at_a, at_b;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  b->Start([](Session&, proto::Envelope) { throw Error("job 3: unknown volume"); }, at_b.OnClose());
  ASSERT_TRUE(a->Deliver(Beat(1)));
  ASSERT_TRUE(RunUntil(io, [&] { return at_a.closes == 1 && at_b.closes == 1; }));
  EXPECT_NE(at_b.reason.find("unknown volume"), std::string::npos) << at_b.reason;
}

TEST(Session, ReadTimeoutClosesASilentPeer) {
  asio::io_context io;
  auto [a_socket, peer] = ConnectedPair(io);
  SessionOptions options = Quiet();
  options.read_timeout = 100ms;
  auto a = Session::Create(std::move(a_socket), options);
  Observer at_a;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  ASSERT_TRUE(RunUntil(
      io, [&] { return at_a.closes > 0; }, 5s));
  EXPECT_NE(at_a.reason.find("no message received"), std::string::npos) << at_a.reason;
}

TEST(Session, CloseGivesUpOnAPeerThatNeverHangsUp) {
  asio::io_context io;
  auto [a_socket, peer] = ConnectedPair(io);  // reads nothing, never closes
  SessionOptions options = Quiet();
  options.close_timeout = 100ms;
  auto a = Session::Create(std::move(a_socket), options);
  Observer at_a;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  a->Close();
  ASSERT_TRUE(RunUntil(
      io, [&] { return at_a.closes > 0; }, 5s));
  EXPECT_NE(at_a.reason.find("timed out"), std::string::npos) << at_a.reason;
}

TEST(Session, ReportsItsPeerAndCanTightenTheFrameLimit) {
  asio::io_context io;
  auto [a_socket, b_socket] = ConnectedPair(io);
  const std::string expected = FormatEndpoint(a_socket.remote_endpoint());
  auto a = Session::Create(std::move(a_socket), Quiet());
  EXPECT_EQ(a->peer(), expected);
  EXPECT_EQ(a->peer().rfind("127.0.0.1:", 0), 0u);
  a->set_max_frame(16);
  EXPECT_THROW(a->Deliver(Chunk(100)), ProtocolError);
}

// The master handles messages on a strand of its own, after the session's reader has already
// gone back to waiting: a limit raised by that handler must apply to the next frame. (The
// reader used to take the limit when it started waiting, and refused the first big result
// of a worker whose hello raised it.)
TEST(Session, ALimitRaisedWhileTheReaderWaitsAppliesToTheNextFrame) {
  asio::io_context io;
  auto [a_socket, b_socket] = ConnectedPair(io);
  SessionOptions small = Quiet();
  small.max_frame = 64;
  auto a = Session::Create(std::move(a_socket), Quiet());
  auto b = Session::Create(std::move(b_socket), small);
  Observer at_a;
  std::vector<size_t> sizes;
  int closes = 0;
  a->Start(at_a.OnMessage(), at_a.OnClose());
  b->Start(
      [&](Session& self, proto::Envelope m) {
        sizes.push_back(m.volume_chunk().data().size());
        if (sizes.size() == 1) {  // "authenticated": raise the limit later, as a posted handler
          asio::post(io, [&self, &a = a] {
            self.set_max_frame(kDefaultMaxFrame);
            EXPECT_TRUE(a->Deliver(Chunk(100000)));
          });
        }
      },
      [&](Session&, const std::string&) { ++closes; });
  ASSERT_TRUE(a->Deliver(Chunk(10)));
  ASSERT_TRUE(RunUntil(io, [&] { return sizes.size() == 2 || closes > 0; }));
  EXPECT_EQ(closes, 0);
  EXPECT_EQ(sizes, (std::vector<size_t>{10, 100000}));
}

}  // namespace
}  // namespace zc::net
