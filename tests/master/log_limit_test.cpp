#include "master/log_limit.h"

#include <gtest/gtest.h>

namespace zc::master {
namespace {

// Issue 23, item 9: a peer flooding the master with errors gets `burst` lines per window, and
// the next window's first line says how many were left out.
TEST(LogLimit, APeerGetsABurstOfLinesPerWindowAndTheRestAreCounted) {
  LogLimit limit(3, std::chrono::seconds(10));
  const LogLimit::Clock::time_point t0{std::chrono::hours(1)};
  int logged = 0;
  for (int i = 0; i < 1000; ++i)
    logged += limit.Admit(t0 + std::chrono::milliseconds(i)).has_value();
  EXPECT_EQ(logged, 3);
  const auto next = limit.Admit(t0 + std::chrono::seconds(11));
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(*next, "(997 similar lines left out) ");
  EXPECT_EQ(*limit.Admit(t0 + std::chrono::seconds(12)), "");
  EXPECT_EQ(LogLimit::Clip(std::string(5000, 'x')).size(), LogLimit::kMaxLineBytes + 3);
  EXPECT_EQ(LogLimit::Clip("short"), "short");
}

}  // namespace
}  // namespace zc::master
