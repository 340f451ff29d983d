// Who may use the master's web interface (docs/live.md): a one-time login token, printed by the
// master as a URL, buys a browser an HttpOnly session cookie; every other request must carry
// that cookie (or, for scrapers and scripts, the farm's secret as a bearer token).
//
//   LoginGate gate(farm_secret);
//   print(gate.login_token());                    // http://127.0.0.1:PORT/?token=...
//   if (auto cookie = gate.Redeem(token)) ...      // Set-Cookie: *cookie; the token is spent
//   if (!gate.Admits(cookie_header, authorization)) 401
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <string>
#include <string_view>

namespace zc::master::http {

class LoginGate {
 public:
  static constexpr const char* kCookieName = "zc_session";
  static constexpr size_t kMaxSessions = 64;  // the oldest session goes first

  // `bearer_secret` empty: no bearer access (only cookies).
  explicit LoginGate(std::string bearer_secret = "");

  // The token that logs a browser in once; after its use a new one takes its place.
  const std::string& login_token() const { return login_token_; }
  // A valid unused token: a new session; the value of the Set-Cookie header that carries it.
  std::optional<std::string> Redeem(std::string_view token);
  // Whether a request with this Cookie header and Authorization header may pass.
  bool Admits(std::string_view cookie_header, std::string_view authorization) const;
  // The session id in a Cookie header, or empty.
  static std::string SessionOf(std::string_view cookie_header);

 private:
  std::string bearer_secret_;
  std::string login_token_;
  std::deque<std::string> sessions_;
};

// 32 random bytes from the system's generator, as 64 hex digits; throws zc::Error without one.
std::string RandomHex32();

}  // namespace zc::master::http
