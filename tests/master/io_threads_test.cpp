#include "master/io_threads.h"

#include <gtest/gtest.h>

#include "common/util/check.h"

namespace zc::master {
namespace {

// Half the hardware threads, 1 on a small machine, at most 4; a number is taken as it is.
TEST(IoThreads, AutoFollowsTheHostAndNumbersAreTakenAsGiven) {
  EXPECT_EQ(AutoIoThreads(0), 1);  // hardware_concurrency() may not know
  EXPECT_EQ(AutoIoThreads(1), 1);
  EXPECT_EQ(AutoIoThreads(2), 1);
  EXPECT_EQ(AutoIoThreads(4), 2);
  EXPECT_EQ(AutoIoThreads(8), 4);  // the simulated 96-worker configuration (docs/farm.md)
  EXPECT_EQ(AutoIoThreads(16), 4);
  EXPECT_EQ(AutoIoThreads(64), 4);
  const auto chosen = ParseIoThreads("auto", 8);
  EXPECT_EQ(chosen.threads, 4);
  EXPECT_TRUE(chosen.automatic);
  EXPECT_EQ(ParseIoThreads("3", 8).threads, 3);
  EXPECT_FALSE(ParseIoThreads("3", 8).automatic);
  for (const char* bad : {"0", "65", "many", ""})
    EXPECT_THROW(ParseIoThreads(bad, 8), Error) << bad;
}

}  // namespace
}  // namespace zc::master
