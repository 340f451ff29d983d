#include "common/net/handshake.h"

#include <algorithm>
#include <array>
#include <cstring>

#include "common/net/auth.h"
#include "common/net/framing.h"
#include "common/net/messages.h"

namespace zc::net {
namespace {

// Sends the refusal, half-closes and waits for the peer to hang up (so the refusal is read,
// not lost to a reset), then throws.
asio::awaitable<void> Refuse(tcp::socket& socket, const proto::Envelope& refusal,
                             const std::string& why) {
  co_await WriteFrame(socket, refusal, kHandshakeMaxFrame);
  error_code ec;
  socket.shutdown(tcp::socket::shutdown_send, ec);
  std::array<uint8_t, 512> discard;
  while (!ec)
    co_await socket.async_read_some(asio::buffer(discard),
                                    asio::redirect_error(asio::use_awaitable, ec));
  throw HandshakeRefused(why);
}

asio::awaitable<void> RefuseWithError(tcp::socket& socket, proto::ErrorCode code,
                                      const std::string& why) {
  const proto::Envelope refusal = ErrorEnvelope(code, why);
  co_await Refuse(socket, refusal, why);
}

bool Serves(const AcceptOptions& options, proto::Role role) {
  return std::find(options.roles.begin(), options.roles.end(), role) != options.roles.end();
}

}  // namespace

asio::awaitable<PeerIdentity> AcceptPeer(tcp::socket& socket, const AcceptOptions& options) {
  const Nonce nonce = MakeNonce();
  proto::Envelope challenge;
  *challenge.mutable_challenge() = MakeChallenge(nonce);
  co_await WriteFrame(socket, challenge, kHandshakeMaxFrame);

  const proto::Envelope answer = co_await ReadFrame(socket, kHandshakeMaxFrame);
  // (Reasons are named locals: g++ 12 mishandles temporaries inside co_await operands.)
  if (!answer.has_auth_response()) {
    const std::string why = "expected an authentication response";
    co_await RefuseWithError(socket, proto::ERROR_UNAUTHENTICATED, why);
  }
  PeerIdentity peer;
  peer.role = answer.auth_response().role();
  peer.name = answer.auth_response().name();
  // A server that asks for a hello checks the role there, against the hello's.
  proto::Envelope result;
  *result.mutable_auth_result() =
      JudgeAuthResponse(options.secret, nonce, answer.auth_response(),
                        options.expect_hello || Serves(options, peer.role), options.refusal);
  if (!result.auth_result().ok()) co_await Refuse(socket, result, options.refusal);
  co_await WriteFrame(socket, result, kHandshakeMaxFrame);
  if (!options.expect_hello) co_return peer;

  proto::Envelope hello = co_await ReadFrame(socket, kHandshakeMaxFrame);
  if (!hello.has_hello()) {
    const std::string why = "expected a hello";
    co_await RefuseWithError(socket, proto::ERROR_BAD_REQUEST, why);
  }
  if (const uint32_t version = hello.hello().protocol_version(); version != kProtocolVersion) {
    const std::string why = "protocol version " + std::to_string(version) +
                            " is not this master's " + std::to_string(kProtocolVersion) +
                            ": run the same ZeroCast release everywhere";
    co_await RefuseWithError(socket, proto::ERROR_VERSION_MISMATCH, why);
  }
  if (hello.hello().role() != peer.role || !Serves(options, peer.role)) {
    const std::string why = "hello role does not match the authenticated role";
    co_await RefuseWithError(socket, proto::ERROR_BAD_REQUEST, why);
  }
  peer.hello = std::move(*hello.mutable_hello());
  co_return peer;
}

asio::awaitable<void> JoinServer(tcp::socket& socket, const JoinOptions& options) {
  const proto::Envelope challenge = co_await ReadFrame(socket, kHandshakeMaxFrame);
  if (!challenge.has_challenge()) throw Error("it sent no challenge");
  proto::Envelope answer;
  *answer.mutable_auth_response() =
      AnswerChallenge(options.secret, challenge.challenge(), options.role, options.name);
  co_await WriteFrame(socket, answer, kHandshakeMaxFrame);

  const proto::Envelope result = co_await ReadFrame(socket, kHandshakeMaxFrame);
  if (result.has_error()) throw HandshakeRefused(result.error().message());
  if (!result.has_auth_result()) throw Error("it sent no authentication result");
  if (!result.auth_result().ok()) throw HandshakeRefused(result.auth_result().message());
  // AnswerChallenge checked the challenge's nonce size.
  Nonce server_nonce;
  std::memcpy(server_nonce.data(), challenge.challenge().nonce().data(), server_nonce.size());
  if (!options.secret.empty() && !VerifyServerProof(options.secret, server_nonce,
                                                    answer.auth_response(), result.auth_result()))
    throw ServerUnproven(
        "it did not prove that it knows the shared secret: it is not the farm's, or its token "
        "differs from this one, or it runs a ZeroCast older than protocol " +
        std::to_string(kProtocolVersion));
  if (!options.hello) co_return;

  proto::Envelope hello;
  *hello.mutable_hello() = *options.hello;
  hello.mutable_hello()->set_protocol_version(kProtocolVersion);
  hello.mutable_hello()->set_role(options.role);
  hello.mutable_hello()->set_name(options.name);
  co_await WriteFrame(socket, hello, kHandshakeMaxFrame);
}

}  // namespace zc::net
