#include "master/http/login_gate.h"

#include <openssl/crypto.h>
#include <openssl/rand.h>

#include <array>
#include <cstdint>

#include "common/util/check.h"

namespace zc::master::http {
namespace {

bool SameSecret(std::string_view a, std::string_view b) {
  return a.size() == b.size() && !a.empty() && CRYPTO_memcmp(a.data(), b.data(), a.size()) == 0;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::string RandomHex32() {
  std::array<unsigned char, 32> bytes{};
  if (RAND_bytes(bytes.data(), static_cast<int>(bytes.size())) != 1)
    throw Error("no random bytes for the web login token (OpenSSL RAND_bytes failed)");
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (const unsigned char b : bytes) {
    hex.push_back(kHex[b >> 4]);
    hex.push_back(kHex[b & 15]);
  }
  return hex;
}

LoginGate::LoginGate(std::string bearer_secret)
    : bearer_secret_(std::move(bearer_secret)), login_token_(RandomHex32()) {}

std::optional<std::string> LoginGate::Redeem(std::string_view token) {
  if (!SameSecret(token, login_token_)) return std::nullopt;
  login_token_ = RandomHex32();
  if (sessions_.size() == kMaxSessions) sessions_.pop_front();
  sessions_.push_back(RandomHex32());
  return std::string(kCookieName) + "=" + sessions_.back() + "; HttpOnly; SameSite=Strict; Path=/";
}

std::string LoginGate::SessionOf(std::string_view cookie_header) {
  while (!cookie_header.empty()) {
    const size_t end = cookie_header.find(';');
    const std::string_view pair = Trim(cookie_header.substr(0, end));
    const size_t eq = pair.find('=');
    if (eq != std::string_view::npos && Trim(pair.substr(0, eq)) == kCookieName)
      return std::string(Trim(pair.substr(eq + 1)));
    if (end == std::string_view::npos) break;
    cookie_header.remove_prefix(end + 1);
  }
  return "";
}

bool LoginGate::Admits(std::string_view cookie_header, std::string_view authorization) const {
  const std::string session = SessionOf(cookie_header);
  for (const std::string& s : sessions_)
    if (SameSecret(session, s)) return true;
  constexpr std::string_view kBearer = "Bearer ";
  return !bearer_secret_.empty() && authorization.substr(0, kBearer.size()) == kBearer &&
         SameSecret(Trim(authorization.substr(kBearer.size())), bearer_secret_);
}

}  // namespace zc::master::http
