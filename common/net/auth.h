// Shared-secret authentication by challenge and response (docs/design.md §6); the secret never goes
// on the wire.
//
//   master: nonce = MakeNonce(), sends Challenge{nonce}
//   peer:   sends AnswerChallenge(secret, challenge, role, name)
//   master: VerifyAuthResponse(secret, nonce, response) → AuthResult
//
// response.hmac = HMAC-SHA256(secret, nonce || uint8(role) || name). The nonce and role have
// fixed sizes, so the concatenation is unambiguous; binding role and name means a response
// cannot be reused under another identity, and a fresh nonce per connection means it cannot
// be replayed. The comparison is constant-time.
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

// The peer's answer. Throws zc::Error if the challenge's nonce is not kNonceBytes long.
proto::AuthResponse AnswerChallenge(std::string_view secret, const proto::Challenge& challenge,
                                    proto::Role role, std::string_view name);

// True when `response` proves `secret` for this nonce and the role and name it carries (a
// worker, client or peer role; anything else fails).
bool VerifyAuthResponse(std::string_view secret, const Nonce& nonce,
                        const proto::AuthResponse& response);

}  // namespace zc::net
