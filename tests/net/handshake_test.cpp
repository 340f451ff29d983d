#include "common/net/handshake.h"

#include <gtest/gtest.h>

#include <cstring>
#include <exception>
#include <optional>
#include <string>

#include "common/net/auth.h"
#include "common/net/framing.h"
#include "common/net/session.h"
#include "tests/support/net_test_util.h"

namespace zc::net {
namespace {

using testing::ConnectedPair;
using testing::RunTask;
using testing::RunUntil;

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

// Both ends of one real connection: the server side runs AcceptPeer; the test plays the
// joining side, with JoinServer or frame by frame.
class Handshake : public ::testing::Test {
 protected:
  Handshake() : pair_(ConnectedPair(io_)) {}

  void Serve(AcceptOptions accept) {
    asio::co_spawn(
        io_,
        [this, accept]() -> asio::awaitable<void> {
          try {
            peer_ = co_await AcceptPeer(pair_.a, accept);
          } catch (const std::exception& e) {
            server_error_ = e.what();
          }
          served_ = true;
        },
        asio::detached);
  }
  // The joining side hangs up, as every refused peer does; the server's side returns.
  void HangUp() {
    pair_.b.close();
    ASSERT_TRUE(RunUntil(io_, [&] { return served_; }));
  }
  // The whole exchange: what the joining side threw ("" when it joined).
  std::string Shake(AcceptOptions accept, const JoinOptions& join) {
    Serve(std::move(accept));
    std::string join_error;
    try {
      RunTask(io_, JoinServer(joiner(), join));
    } catch (const std::exception& e) {
      join_error = e.what();
      pair_.b.close();
    }
    EXPECT_TRUE(RunUntil(io_, [&] { return served_; }));
    return join_error;
  }
  tcp::socket& joiner() { return pair_.b; }

  asio::io_context io_;
  testing::SocketPair pair_;  // a: the server's end, b: the joining peer's
  std::optional<PeerIdentity> peer_;
  std::string server_error_;
  bool served_ = false;
};

TEST_F(Handshake, AWorkerWithTheSecretIsAdmittedWithItsHello) {
  EXPECT_EQ(Shake(Master("s3cret"), Worker("s3cret")), "");
  EXPECT_EQ(server_error_, "");
  ASSERT_TRUE(peer_);
  EXPECT_EQ(peer_->role, proto::ROLE_WORKER);
  EXPECT_EQ(peer_->name, "w1");
  EXPECT_EQ(peer_->hello.protocol_version(), kProtocolVersion);
  EXPECT_EQ(peer_->hello.role(), proto::ROLE_WORKER);
  EXPECT_EQ(peer_->hello.name(), "w1");
  EXPECT_EQ(peer_->hello.threads(), 3u);
  EXPECT_EQ(peer_->hello.host(), "render-node");
}

TEST_F(Handshake, AWrongSecretIsRefusedOnBothSidesWithTheReason) {
  const std::string join_error = Shake(Master("s3cret"), Worker("guess"));
  EXPECT_FALSE(peer_);
  EXPECT_NE(server_error_.find("wrong token"), std::string::npos) << server_error_;
  EXPECT_NE(join_error.find("does not match the master's"), std::string::npos) << join_error;
}

TEST_F(Handshake, WithoutASecretAnyPeerIsAdmitted) {
  EXPECT_EQ(Shake(Master(""), Worker("")), "");
  EXPECT_TRUE(peer_);
}

// Mutual authentication: the server's proof answers the peer's own nonce.
TEST_F(Handshake, AServerThatKnowsTheSecretProvesIt) {
  Serve(Master("s3cret"));
  const proto::Envelope challenge = RunTask(io_, ReadFrame(joiner()));
  proto::Envelope answer;
  *answer.mutable_auth_response() =
      AnswerChallenge("s3cret", challenge.challenge(), proto::ROLE_WORKER, "w1");
  RunTask(io_, WriteFrame(joiner(), answer));
  const proto::Envelope result = RunTask(io_, ReadFrame(joiner()));
  HangUp();
  ASSERT_TRUE(result.auth_result().ok());
  Nonce server_nonce;
  std::memcpy(server_nonce.data(), challenge.challenge().nonce().data(), server_nonce.size());
  EXPECT_TRUE(
      VerifyServerProof("s3cret", server_nonce, answer.auth_response(), result.auth_result()));
  // The proof is bound to this connection and this peer, and to the secret.
  EXPECT_FALSE(
      VerifyServerProof("guess", server_nonce, answer.auth_response(), result.auth_result()));
  proto::AuthResponse renamed = answer.auth_response();
  renamed.set_name("w2");
  EXPECT_FALSE(VerifyServerProof("s3cret", server_nonce, renamed, result.auth_result()));
  proto::AuthResponse other_nonce = answer.auth_response();
  const Nonce fresh = MakeNonce();
  other_nonce.set_nonce(fresh.data(), fresh.size());
  EXPECT_FALSE(VerifyServerProof("s3cret", server_nonce, other_nonce, result.auth_result()));
}

// A fake server that does not know the secret admits anyone and can prove nothing: a peer
// that has a secret hangs up on it, saying why.
TEST_F(Handshake, APeerWithASecretDoesNotTrustAServerThatCannotProveIt) {
  const std::string join_error = Shake(Master(""), Worker("s3cret"));
  EXPECT_NE(join_error.find("did not prove that it knows the shared secret"), std::string::npos)
      << join_error;
  // Nor one that answers with a proof made up without the secret.
  proto::AuthResult forged;
  forged.set_ok(true);
  forged.set_proof(std::string(kAuthDigestBytes, 'x'));
  const Nonce nonce = MakeNonce();
  const proto::AuthResponse sent =
      AnswerChallenge("s3cret", MakeChallenge(nonce), proto::ROLE_WORKER, "w1");
  EXPECT_FALSE(VerifyServerProof("s3cret", nonce, sent, forged));
}

TEST_F(Handshake, ARoleTheServerDoesNotServeIsRefusedAtTheHello) {
  JoinOptions peer = Worker("s3cret");
  peer.role = proto::ROLE_PEER;  // a cell client at the master's door
  Serve(Master("s3cret"));
  RunTask(io_, JoinServer(joiner(), peer));  // authenticated: the role is the hello's to check
  // The joining side learns it from the first message after its hello, as a session would.
  const proto::Envelope refusal = RunTask(io_, ReadFrame(joiner()));
  HangUp();
  EXPECT_FALSE(peer_);
  EXPECT_NE(server_error_.find("hello role"), std::string::npos) << server_error_;
  ASSERT_TRUE(refusal.has_error());
  EXPECT_EQ(refusal.error().code(), proto::ERROR_BAD_REQUEST);
}

TEST_F(Handshake, AnotherProtocolVersionIsRefusedByName) {
  // A peer of another release: it authenticates, then says hello with its own version.
  Serve(Master(""));
  JoinOptions old = Worker("");
  old.hello.reset();
  RunTask(io_, JoinServer(joiner(), old));
  proto::Envelope hello;
  hello.mutable_hello()->set_protocol_version(kProtocolVersion - 1);
  hello.mutable_hello()->set_role(proto::ROLE_WORKER);
  RunTask(io_, WriteFrame(joiner(), hello));
  const proto::Envelope refusal = RunTask(io_, ReadFrame(joiner()));
  HangUp();
  ASSERT_TRUE(refusal.has_error());
  EXPECT_EQ(refusal.error().code(), proto::ERROR_VERSION_MISMATCH);
  EXPECT_NE(refusal.error().message().find("protocol version"), std::string::npos);
  EXPECT_FALSE(peer_);
}

AcceptOptions CellServer() {
  AcceptOptions options;
  options.secret = "s3cret";
  options.roles = {proto::ROLE_PEER};
  options.expect_hello = false;
  options.refusal = "wrong token: the shared secret does not match this worker's";
  return options;
}

JoinOptions CellClient(proto::Role role) {
  JoinOptions options;
  options.secret = "s3cret";
  options.role = role;
  options.name = "w2";
  return options;
}

TEST_F(Handshake, AServerWithoutHelloAdmitsThePeerWhenItAuthenticates) {
  EXPECT_EQ(Shake(CellServer(), CellClient(proto::ROLE_PEER)), "");
  ASSERT_TRUE(peer_);
  EXPECT_EQ(peer_->role, proto::ROLE_PEER);
  EXPECT_EQ(peer_->name, "w2");
  EXPECT_EQ(peer_->hello.ByteSizeLong(), 0u);  // nothing asked, nothing read
}

TEST_F(Handshake, AServerWithoutHelloChecksTheRoleWhenItAuthenticates) {
  const std::string join_error = Shake(CellServer(), CellClient(proto::ROLE_WORKER));
  EXPECT_FALSE(peer_);
  EXPECT_NE(join_error.find("this worker's"), std::string::npos) << join_error;
}

TEST_F(Handshake, JunkInsteadOfAnAnswerIsRefused) {
  Serve(Master("s3cret"));
  EXPECT_TRUE(RunTask(io_, ReadFrame(joiner())).has_challenge());
  proto::Envelope hello;  // a hello before any answer
  hello.mutable_hello()->set_protocol_version(kProtocolVersion);
  RunTask(io_, WriteFrame(joiner(), hello));
  const proto::Envelope refusal = RunTask(io_, ReadFrame(joiner()));
  HangUp();
  EXPECT_EQ(refusal.error().code(), proto::ERROR_UNAUTHENTICATED);
  EXPECT_NE(server_error_.find("expected an authentication response"), std::string::npos);
}

// What the peer sends right after its hello is the session's: the handshake read exactly
// its own frames.
TEST_F(Handshake, WhatFollowsTheHelloStaysForTheSession) {
  Serve(Master(""));
  RunTask(io_, [&]() -> asio::awaitable<void> {
    co_await JoinServer(joiner(), Worker(""));
    proto::Envelope beat;
    beat.mutable_heartbeat()->set_sent_unix_ms(42);
    co_await WriteFrame(joiner(), beat);
  }());
  ASSERT_TRUE(RunUntil(io_, [&] { return served_; }));
  ASSERT_TRUE(peer_);
  auto session = Session::Create(std::move(pair_.a));
  int64_t got = 0;
  session->Start([&](Session&, proto::Envelope m) { got = m.heartbeat().sent_unix_ms(); },
                 [](Session&, const std::string&) {});
  EXPECT_TRUE(RunUntil(io_, [&] { return got == 42; }));
  session->Abort("done");
  RunUntil(io_, [&] { return !session->accepting(); });
}

}  // namespace
}  // namespace zc::net
