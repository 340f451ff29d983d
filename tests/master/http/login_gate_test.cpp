#include "master/http/login_gate.h"

#include <gtest/gtest.h>

namespace zc::master::http {
namespace {

std::string CookieValue(const std::string& set_cookie) {
  return set_cookie.substr(0, set_cookie.find(';'));
}

TEST(LoginGate, ATokenLogsInOnceAndANewOneTakesItsPlace) {
  LoginGate gate;
  const std::string first = gate.login_token();
  EXPECT_EQ(first.size(), 64u);
  const auto cookie = gate.Redeem(first);
  ASSERT_TRUE(cookie.has_value());
  EXPECT_NE(cookie->find("HttpOnly"), std::string::npos);
  EXPECT_FALSE(gate.Redeem(first).has_value());
  EXPECT_NE(gate.login_token(), first);
  EXPECT_TRUE(gate.Admits(CookieValue(*cookie), ""));
  EXPECT_TRUE(gate.Admits("theme=dark; " + CookieValue(*cookie) + "; x=1", ""));
}

TEST(LoginGate, WrongOrMissingCredentialsAreRefused) {
  LoginGate gate;
  EXPECT_FALSE(gate.Redeem("").has_value());
  EXPECT_FALSE(gate.Redeem(gate.login_token().substr(1)).has_value());
  EXPECT_FALSE(gate.Admits("", ""));
  EXPECT_FALSE(gate.Admits("zc_session=", ""));
  EXPECT_FALSE(gate.Admits("zc_session=" + gate.login_token(), ""));  // a token is no session
  EXPECT_FALSE(gate.Admits("", "Bearer "));                           // no secret configured
}

TEST(LoginGate, TheFarmSecretAdmitsAsABearerToken) {
  LoginGate gate("farm-secret");
  EXPECT_TRUE(gate.Admits("", "Bearer farm-secret"));
  EXPECT_FALSE(gate.Admits("", "Bearer farm-secre"));
  EXPECT_FALSE(gate.Admits("", "Basic farm-secret"));
}

TEST(LoginGate, KeepsABoundedNumberOfSessions) {
  LoginGate gate;
  const std::string oldest = CookieValue(*gate.Redeem(gate.login_token()));
  std::string newest;
  for (size_t i = 0; i < LoginGate::kMaxSessions; ++i)
    newest = CookieValue(*gate.Redeem(gate.login_token()));
  EXPECT_FALSE(gate.Admits(oldest, ""));
  EXPECT_TRUE(gate.Admits(newest, ""));
}

}  // namespace
}  // namespace zc::master::http
