// Shared-secret authentication by challenge and response (docs/design.md §6); the secret never goes
// on the wire.
//
//   master: nonce = MakeNonce(), sends Challenge{nonce}
//   peer:   sends response = AnswerChallenge(secret, challenge, role, name)
//   master: sends JudgeAuthResponse(secret, nonce, response, ...)  (VerifyAuthResponse inside)
//   peer:   VerifyServerProof(secret, challenge nonce, response, result), or it hangs up
//
// response.hmac = HMAC-SHA256(secret, nonce || uint8(role) || name). The nonce and role have
// fixed sizes, so the concatenation is unambiguous; binding role and name means a response
// cannot be reused under another identity, and a fresh nonce per connection means it cannot
// be replayed. The comparison is constant-time.
//
// The other way (a fake master must not be obeyed): the response carries a fresh nonce of the
// peer's, and result.proof = HMAC-SHA256(K, peer nonce || master nonce || uint8(role) || name)
// with K = HMAC-SHA256(secret, "zerocast server proof"). No peer ever keys an HMAC with K, and
// K itself is an HMAC of 21 bytes, which no response's message (at least 33) can be, so a fake
// master cannot make a peer compute a proof for it.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "proto/zerocast.pb.h"

namespace zc::net {

inline constexpr size_t kNonceBytes = 32;
inline constexpr size_t kAuthDigestBytes = 32;  // SHA-256
inline constexpr size_t kMaxTokenFileBytes = 4096;
using Nonce = std::array<uint8_t, kNonceBytes>;
using AuthDigest = std::array<uint8_t, kAuthDigestBytes>;

// The secret in a token file (--token-file): its contents without surrounding whitespace.
// Throws zc::Error naming the file when it is missing or unreadable, empty after trimming, or
// larger than kMaxTokenFileBytes (not a token file).
std::string ReadTokenFile(const std::string& path);

// kNonceBytes from OpenSSL's CSPRNG; throws zc::Error if it has no entropy.
Nonce MakeNonce();

proto::Challenge MakeChallenge(const Nonce& nonce);

AuthDigest ComputeAuthDigest(std::string_view secret, const Nonce& nonce, proto::Role role,
                             std::string_view name);

// The peer's answer, with a fresh nonce of its own for the server's proof. Throws zc::Error if
// the challenge's nonce is not kNonceBytes long.
proto::AuthResponse AnswerChallenge(std::string_view secret, const proto::Challenge& challenge,
                                    proto::Role role, std::string_view name);

// True when `response` proves `secret` for this nonce and the role and name it carries (a
// worker, client or peer role; anything else fails).
bool VerifyAuthResponse(std::string_view secret, const Nonce& nonce,
                        const proto::AuthResponse& response);

AuthDigest ComputeServerProof(std::string_view secret, const Nonce& peer_nonce,
                              const Nonce& server_nonce, proto::Role role, std::string_view name);

// The server's verdict on `response` to its challenge `nonce`: ok, with the proof of `secret`
// when there is one (and the response carries a nonce), if the response proves the secret (or
// the server has none) and `role_served`; otherwise not ok, with `refusal` as its message.
proto::AuthResult JudgeAuthResponse(std::string_view secret, const Nonce& nonce,
                                    const proto::AuthResponse& response, bool role_served,
                                    std::string_view refusal);

// True when `result` proves `secret` for the connection whose challenge nonce was
// `server_nonce` and whose answer was `sent`.
bool VerifyServerProof(std::string_view secret, const Nonce& server_nonce,
                       const proto::AuthResponse& sent, const proto::AuthResult& result);

}  // namespace zc::net
