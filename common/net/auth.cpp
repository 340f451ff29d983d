#include "common/net/auth.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include <cerrno>
#include <climits>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::net {

std::string ReadTokenFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Error("token file '" + path + "' is a directory, not a file holding the secret");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw Error("cannot read token file '" + path + "': " + std::strerror(errno));
  }
  // Read one byte past the limit so an oversized file (or a device) is detected, not slurped.
  std::string text(kMaxTokenFileBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw Error("cannot read token file '" + path + "'");
  text.resize(static_cast<size_t>(in.gcount()));
  if (text.size() > kMaxTokenFileBytes) {
    throw Error("token file '" + path + "' is larger than " + std::to_string(kMaxTokenFileBytes) +
                " bytes; it should hold only the shared secret");
  }
  std::string secret = Trim(text);
  if (secret.empty()) {
    throw Error("token file '" + path + "' is empty; put the farm's shared secret in it");
  }
  return secret;
}

Nonce MakeNonce() {
  Nonce nonce;
  if (RAND_bytes(nonce.data(), static_cast<int>(nonce.size())) != 1) {
    throw Error("cannot generate an authentication nonce: OpenSSL's random generator failed");
  }
  return nonce;
}

proto::Challenge MakeChallenge(const Nonce& nonce) {
  proto::Challenge challenge;
  challenge.set_nonce(nonce.data(), nonce.size());
  return challenge;
}

AuthDigest ComputeAuthDigest(std::string_view secret, const Nonce& nonce, proto::Role role,
                             std::string_view name) {
  ZC_CHECK(secret.size() <= INT_MAX);
  ZC_CHECK(role >= 0 && role <= 255);
  std::vector<uint8_t> message(nonce.begin(), nonce.end());
  message.push_back(static_cast<uint8_t>(role));
  message.insert(message.end(), name.begin(), name.end());
  AuthDigest digest{};
  unsigned int digest_size = 0;
  const unsigned char* out = HMAC(EVP_sha256(), secret.data(), static_cast<int>(secret.size()),
                                  message.data(), message.size(), digest.data(), &digest_size);
  ZC_CHECK(out != nullptr && digest_size == digest.size());
  return digest;
}

proto::AuthResponse AnswerChallenge(std::string_view secret, const proto::Challenge& challenge,
                                    proto::Role role, std::string_view name) {
  if (challenge.nonce().size() != kNonceBytes) {
    throw Error("the master's challenge has a nonce of " +
                std::to_string(challenge.nonce().size()) + " bytes, expected " +
                std::to_string(kNonceBytes));
  }
  Nonce nonce;
  std::memcpy(nonce.data(), challenge.nonce().data(), nonce.size());
  const AuthDigest digest = ComputeAuthDigest(secret, nonce, role, name);
  const Nonce own = MakeNonce();
  proto::AuthResponse response;
  response.set_hmac(digest.data(), digest.size());
  response.set_role(role);
  response.set_name(std::string(name));
  response.set_nonce(own.data(), own.size());
  return response;
}

bool VerifyAuthResponse(std::string_view secret, const Nonce& nonce,
                        const proto::AuthResponse& response) {
  if (response.role() != proto::ROLE_WORKER && response.role() != proto::ROLE_CLIENT &&
      response.role() != proto::ROLE_PEER) {
    return false;
  }
  if (response.hmac().size() != kAuthDigestBytes) return false;
  const AuthDigest expected = ComputeAuthDigest(secret, nonce, response.role(), response.name());
  return CRYPTO_memcmp(expected.data(), response.hmac().data(), expected.size()) == 0;
}

namespace {

constexpr std::string_view kServerProofLabel = "zerocast server proof";

bool ToNonce(const std::string& bytes, Nonce& nonce) {
  if (bytes.size() != kNonceBytes) return false;
  std::memcpy(nonce.data(), bytes.data(), nonce.size());
  return true;
}

}  // namespace

AuthDigest ComputeServerProof(std::string_view secret, const Nonce& peer_nonce,
                              const Nonce& server_nonce, proto::Role role, std::string_view name) {
  ZC_CHECK(secret.size() <= INT_MAX);
  ZC_CHECK(role >= 0 && role <= 255);
  AuthDigest key{};
  unsigned int key_size = 0;
  ZC_CHECK(HMAC(EVP_sha256(), secret.data(), static_cast<int>(secret.size()),
                reinterpret_cast<const unsigned char*>(kServerProofLabel.data()),
                kServerProofLabel.size(), key.data(), &key_size) != nullptr &&
           key_size == key.size());
  std::vector<uint8_t> message(peer_nonce.begin(), peer_nonce.end());
  message.insert(message.end(), server_nonce.begin(), server_nonce.end());
  message.push_back(static_cast<uint8_t>(role));
  message.insert(message.end(), name.begin(), name.end());
  AuthDigest proof{};
  unsigned int proof_size = 0;
  ZC_CHECK(HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), message.data(),
                message.size(), proof.data(), &proof_size) != nullptr &&
           proof_size == proof.size());
  return proof;
}

proto::AuthResult JudgeAuthResponse(std::string_view secret, const Nonce& nonce,
                                    const proto::AuthResponse& response, bool role_served,
                                    std::string_view refusal) {
  proto::AuthResult result;
  const bool ok = (secret.empty() || VerifyAuthResponse(secret, nonce, response)) && role_served;
  result.set_ok(ok);
  if (!ok) {
    result.set_message(std::string(refusal));
    return result;
  }
  // A peer of an older protocol sends no nonce: it is admitted here and refused at its hello,
  // where the versions are compared and the message says so.
  Nonce peer_nonce;
  if (!secret.empty() && ToNonce(response.nonce(), peer_nonce)) {
    const AuthDigest proof =
        ComputeServerProof(secret, peer_nonce, nonce, response.role(), response.name());
    result.set_proof(proof.data(), proof.size());
  }
  return result;
}

bool VerifyServerProof(std::string_view secret, const Nonce& server_nonce,
                       const proto::AuthResponse& sent, const proto::AuthResult& result) {
  Nonce peer_nonce;
  if (!ToNonce(sent.nonce(), peer_nonce) || result.proof().size() != kAuthDigestBytes) return false;
  const AuthDigest expected =
      ComputeServerProof(secret, peer_nonce, server_nonce, sent.role(), sent.name());
  return CRYPTO_memcmp(expected.data(), result.proof().data(), expected.size()) == 0;
}

}  // namespace zc::net
