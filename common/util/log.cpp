#include "common/util/log.h"

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>

#include <memory>

#include "common/util/check.h"

namespace zc::log {
namespace {

std::shared_ptr<spdlog::logger> MakeLogger(const std::string& program) {
  auto logger =
      std::make_shared<spdlog::logger>(program, std::make_shared<spdlog::sinks::stderr_sink_mt>());
  // UTC with a Z: the lines of a master and its workers on other hosts sort together.
  logger->set_formatter(std::make_unique<spdlog::pattern_formatter>(
      "%Y-%m-%dT%H:%M:%S.%eZ %-7l %n: %v", spdlog::pattern_time_type::utc));
  logger->set_level(spdlog::level::info);
  logger->flush_on(spdlog::level::trace);  // stderr is read by people and tests as it happens
  return logger;
}

std::shared_ptr<spdlog::logger>& Instance() {
  static std::shared_ptr<spdlog::logger> logger = MakeLogger("zerocast");
  return logger;
}

}  // namespace

spdlog::logger& Logger() {
  return *Instance();
}

spdlog::level::level_enum ParseLevel(const std::string& name, const std::string& flag) {
  if (name == "debug") return spdlog::level::debug;
  if (name == "info") return spdlog::level::info;
  if (name == "warning" || name == "warn") return spdlog::level::warn;
  if (name == "error") return spdlog::level::err;
  if (name == "off") return spdlog::level::off;
  throw zc::Error(flag + " '" + name + "': expected one of " + kLevelNames);
}

void Init(const std::string& program, const std::string& level, const std::string& flag) {
  const spdlog::level::level_enum parsed = ParseLevel(level, flag);
  auto logger = MakeLogger(program);
  logger->set_level(parsed);
  Instance() = std::move(logger);
}

}  // namespace zc::log
