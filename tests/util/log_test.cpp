#include "common/util/log.h"

#include <gtest/gtest.h>

#include "common/util/check.h"

namespace zc {
namespace {

TEST(Log, LevelsByNameAndAClearErrorOtherwise) {
  EXPECT_EQ(log::ParseLevel("debug", "--log-level"), spdlog::level::debug);
  EXPECT_EQ(log::ParseLevel("info", "--log-level"), spdlog::level::info);
  EXPECT_EQ(log::ParseLevel("warning", "--log-level"), spdlog::level::warn);
  EXPECT_EQ(log::ParseLevel("error", "--log-level"), spdlog::level::err);
  EXPECT_EQ(log::ParseLevel("off", "--log-level"), spdlog::level::off);
  try {
    log::ParseLevel("verbose", "--log-level");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--log-level 'verbose'"), std::string::npos) << e.what();
  }
  log::Init("zerocast-test", "warning");
  EXPECT_EQ(log::Logger().name(), "zerocast-test");
  EXPECT_FALSE(log::Logger().should_log(spdlog::level::info));
  EXPECT_TRUE(log::Logger().should_log(spdlog::level::warn));
}

}  // namespace
}  // namespace zc
