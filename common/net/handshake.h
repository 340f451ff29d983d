// The opening of every farm connection (docs/design.md §6), written once for every peer: the master
// and a worker's cell server accept with AcceptPeer; workers, clients, cell clients and the
// master-load bench join with JoinServer.
//
//   server                                  joining peer
//   Challenge{fresh nonce}            ──▶
//                                     ◀──   AuthResponse{HMAC(secret, nonce ‖ role ‖ name),
//                                                        a fresh nonce of the peer's}
//   AuthResult{ok, why not, proof}    ──▶   (the proof answers the peer's nonce: common/net/auth.h)
//                                     ◀──   Hello{protocol version, role, name, ...}  (master)
//
//   PeerIdentity peer = co_await AcceptPeer(socket, {secret, {ROLE_WORKER, ROLE_CLIENT}});
//   co_await JoinServer(socket, {secret, ROLE_WORKER, name, hello});
//
// Each step reads or writes exactly one frame, so what the peer sends after its hello stays in
// the socket for the Session that takes the connection over. Frames are limited to
// kHandshakeMaxFrame until the peer has proven the secret.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/net/asio.h"
#include "common/util/check.h"
#include "proto/zerocast.pb.h"

namespace zc::net {

inline constexpr uint32_t kHandshakeMaxFrame = 64 * 1024;

// The other side said no; what() is its reason, in words a user can act on.
class HandshakeRefused : public Error {
 public:
  using Error::Error;
};

// The server accepted us but could not prove that it knows the secret: it is not the one we
// meant to join (or not of this release). what() says so; nothing it says may be obeyed.
class ServerUnproven : public Error {
 public:
  using Error::Error;
};

struct PeerIdentity {
  proto::Role role = proto::ROLE_UNSPECIFIED;  // proven by the HMAC (any, without a secret)
  std::string name;                            // bound into the HMAC
  proto::Hello hello;                          // its introduction, when the server asks for one
};

struct AcceptOptions {
  std::string secret;              // empty: every peer is accepted (the owner keeps to loopback)
  std::vector<proto::Role> roles;  // the roles this server serves
  bool expect_hello = true;        // the master's peers introduce themselves; cell clients do not
  std::string refusal = "wrong token: the shared secret does not match the master's";
};

struct JoinOptions {
  std::string secret;
  proto::Role role = proto::ROLE_UNSPECIFIED;
  std::string name;
  // Sent once authenticated, with the protocol version, role and name filled in; none for a
  // server that asks for no hello.
  std::optional<proto::Hello> hello;
};

// Server side. A peer that fails a step is told why (an AuthResult or an Error, as the step
// has it), the connection is half-closed and drained, and HandshakeRefused is thrown. A broken
// connection throws ProtocolError. Bound its time from outside (close the socket).
asio::awaitable<PeerIdentity> AcceptPeer(tcp::socket& socket, const AcceptOptions& options);

// Joining side. Throws HandshakeRefused with the server's reason, ServerUnproven when the
// joining side has a secret and the server did not prove it, ProtocolError for a broken
// connection and zc::Error for a server that does not speak the protocol.
asio::awaitable<void> JoinServer(tcp::socket& socket, const JoinOptions& options);

}  // namespace zc::net
