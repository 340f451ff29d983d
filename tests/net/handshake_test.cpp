#include "common/net/handshake.h"

#include <gtest/gtest.h>

#include <exception>
#include <optional>
#include <string>

#include "common/net/framing.h"
#include "common/net/session.h"
#include "tests/net/net_test_util.h"

namespace zc::net {
namespace {

using testing::ConnectedPair;
using testing::RunTask;
using testing::RunUntil;

// Both sides of one handshake over a real connection: what the server returned or threw, and
// what the joining side threw (nothing when it joined).
struct Outcome {
  std::optional<PeerIdentity> peer;
  std::string server_error, join_error;
};

// Starts the server's side; `served` is set when it has returned or thrown.
void SpawnServer(asio::io_context& io, tcp::socket& server, AcceptOptions accept, Outcome& outcome,
                 bool& served) {
  asio::co_spawn(
      io,
      [&server, accept, &outcome, &served]() -> asio::awaitable<void> {
        try {
          outcome.peer = co_await AcceptPeer(server, accept);
        } catch (const std::exception& e) {
          outcome.server_error = e.what();
        }
        served = true;
      },
      asio::detached);
}

Outcome Shake(asio::io_context& io, tcp::socket& server, tcp::socket& joiner,
              const AcceptOptions& accept, const JoinOptions& join) {
  Outcome outcome;
  bool served = false;
  SpawnServer(io, server, accept, outcome, served);
  try {
    RunTask(io, JoinServer(joiner, join));
  } catch (const std::exception& e) {
    outcome.join_error = e.what();
    joiner.close();  // as every joining peer does when refused: the server's drain ends
  }
  EXPECT_TRUE(RunUntil(io, [&] { return served; }));
  return outcome;
}

AcceptOptions Master(std::string secret) {
  AcceptOptions options;
  options.secret = std::move(secret);
  options.roles = {proto::ROLE_WORKER, proto::ROLE_CLIENT};
  return options;
}

JoinOptions Worker(std::string secret) {
  JoinOptions options;
  options.secret = std::move(secret);
  options.role = proto::ROLE_WORKER;
  options.name = "w1";
  options.hello.emplace();
  options.hello->set_threads(3);
  options.hello->set_host("render-node");
  return options;
}

TEST(Handshake, AWorkerWithTheSecretIsAdmittedWithItsHello) {
  asio::io_context io;
  auto [server, joiner] = ConnectedPair(io);
  const Outcome o = Shake(io, server, joiner, Master("s3cret"), Worker("s3cret"));
  EXPECT_EQ(o.server_error, "");
  EXPECT_EQ(o.join_error, "");
  ASSERT_TRUE(o.peer);
  EXPECT_EQ(o.peer->role, proto::ROLE_WORKER);
  EXPECT_EQ(o.peer->name, "w1");
  EXPECT_EQ(o.peer->hello.protocol_version(), kProtocolVersion);
  EXPECT_EQ(o.peer->hello.role(), proto::ROLE_WORKER);
  EXPECT_EQ(o.peer->hello.name(), "w1");
  EXPECT_EQ(o.peer->hello.threads(), 3u);
  EXPECT_EQ(o.peer->hello.host(), "render-node");
}

TEST(Handshake, AWrongSecretIsRefusedOnBothSidesWithTheReason) {
  asio::io_context io;
  auto [server, joiner] = ConnectedPair(io);
  const Outcome o = Shake(io, server, joiner, Master("s3cret"), Worker("guess"));
  EXPECT_FALSE(o.peer);
  EXPECT_NE(o.server_error.find("wrong token"), std::string::npos) << o.server_error;
  EXPECT_NE(o.join_error.find("does not match the master's"), std::string::npos) << o.join_error;
}

TEST(Handshake, WithoutASecretAnyPeerIsAdmitted) {
  asio::io_context io;
  auto [server, joiner] = ConnectedPair(io);
  const Outcome o = Shake(io, server, joiner, Master(""), Worker("anything"));
  EXPECT_EQ(o.join_error, "");
  EXPECT_TRUE(o.peer);
}

TEST(Handshake, ARoleTheServerDoesNotServeIsRefusedAtTheHello) {
  asio::io_context io;
  auto [server, joiner] = ConnectedPair(io);
  JoinOptions peer = Worker("s3cret");
  peer.role = proto::ROLE_PEER;  // a cell client at the master's door
  Outcome o;
  bool served = false;
  SpawnServer(io, server, Master("s3cret"), o, served);
  RunTask(io, JoinServer(joiner, peer));  // authenticated: the role is the hello's to check
  // The joining side learns it from the first message after its hello, as a session would.
  const proto::Envelope refusal = RunTask(io, ReadFrame(joiner));
  joiner.close();
  ASSERT_TRUE(RunUntil(io, [&] { return served; }));
  EXPECT_FALSE(o.peer);
  EXPECT_NE(o.server_error.find("hello role"), std::string::npos) << o.server_error;
  ASSERT_TRUE(refusal.has_error());
  EXPECT_EQ(refusal.error().code(), proto::ERROR_BAD_REQUEST);
}

TEST(Handshake, AnotherProtocolVersionIsRefusedByName) {
  asio::io_context io;
  auto [server, joiner] = ConnectedPair(io);
  // A peer of another release: the same exchange by hand, with its own version in the hello.
  Outcome o;
  bool served = false;
  SpawnServer(io, server, Master(""), o, served);
  JoinOptions old = Worker("");
  old.hello.reset();  // authenticate only
  RunTask(io, JoinServer(joiner, old));
  proto::Envelope hello;
  hello.mutable_hello()->set_protocol_version(kProtocolVersion - 1);
  hello.mutable_hello()->set_role(proto::ROLE_WORKER);
  RunTask(io, WriteFrame(joiner, hello));
  const proto::Envelope refusal = RunTask(io, ReadFrame(joiner));
  joiner.close();
  ASSERT_TRUE(RunUntil(io, [&] { return served; }));
  ASSERT_TRUE(refusal.has_error());
  EXPECT_EQ(refusal.error().code(), proto::ERROR_VERSION_MISMATCH);
  EXPECT_NE(refusal.error().message().find("protocol version"), std::string::npos);
  EXPECT_FALSE(o.peer);
}

TEST(Handshake, AServerWithoutHelloChecksTheRoleWhenItAuthenticates) {
  AcceptOptions cell_server;
  cell_server.secret = "s3cret";
  cell_server.roles = {proto::ROLE_PEER};
  cell_server.expect_hello = false;
  cell_server.refusal = "wrong token: the shared secret does not match this worker's";
  JoinOptions cell_client;
  cell_client.secret = "s3cret";
  cell_client.role = proto::ROLE_PEER;
  cell_client.name = "w2";
  {
    asio::io_context io;
    auto [server, joiner] = ConnectedPair(io);
    const Outcome o = Shake(io, server, joiner, cell_server, cell_client);
    ASSERT_TRUE(o.peer);
    EXPECT_EQ(o.peer->role, proto::ROLE_PEER);
    EXPECT_EQ(o.peer->name, "w2");
    EXPECT_EQ(o.peer->hello.ByteSizeLong(), 0u);  // nothing asked, nothing read
  }
  {
    asio::io_context io;
    auto [server, joiner] = ConnectedPair(io);
    JoinOptions worker = cell_client;
    worker.role = proto::ROLE_WORKER;
    const Outcome o = Shake(io, server, joiner, cell_server, worker);
    EXPECT_FALSE(o.peer);
    EXPECT_NE(o.join_error.find("this worker's"), std::string::npos) << o.join_error;
  }
}

TEST(Handshake, JunkInsteadOfAnAnswerIsRefused) {
  asio::io_context io;
  auto [server, joiner] = ConnectedPair(io);
  Outcome o;
  bool served = false;
  SpawnServer(io, server, Master("s3cret"), o, served);
  EXPECT_TRUE(RunTask(io, ReadFrame(joiner)).has_challenge());
  proto::Envelope hello;  // a hello before any answer
  hello.mutable_hello()->set_protocol_version(kProtocolVersion);
  RunTask(io, WriteFrame(joiner, hello));
  const proto::Envelope refusal = RunTask(io, ReadFrame(joiner));
  joiner.close();
  ASSERT_TRUE(RunUntil(io, [&] { return served; }));
  EXPECT_EQ(refusal.error().code(), proto::ERROR_UNAUTHENTICATED);
  EXPECT_NE(o.server_error.find("expected an authentication response"), std::string::npos);
}

// What the peer sends right after its hello is the session's: the handshake read exactly
// its own frames.
TEST(Handshake, WhatFollowsTheHelloStaysForTheSession) {
  asio::io_context io;
  auto [server, joiner] = ConnectedPair(io);
  Outcome o;
  bool served = false;
  SpawnServer(io, server, Master(""), o, served);
  RunTask(io, [&]() -> asio::awaitable<void> {
    co_await JoinServer(joiner, Worker(""));
    proto::Envelope beat;
    beat.mutable_heartbeat()->set_sent_unix_ms(42);
    co_await WriteFrame(joiner, beat);
  }());
  ASSERT_TRUE(RunUntil(io, [&] { return served; }));
  auto session = Session::Create(std::move(server));
  int64_t got = 0;
  session->Start([&](Session&, proto::Envelope m) { got = m.heartbeat().sent_unix_ms(); },
                 [](Session&, const std::string&) {});
  EXPECT_TRUE(RunUntil(io, [&] { return got == 42; }));
  session->Abort("done");
  RunUntil(io, [&] { return !session->accepting(); });
}

}  // namespace
}  // namespace zc::net
