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
  proto::AuthResponse response;
  response.set_hmac(digest.data(), digest.size());
  response.set_role(role);
  response.set_name(std::string(name));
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

}  // namespace zc::net
