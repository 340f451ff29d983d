// The programs' log: spdlog, one line per event on stderr, with a UTC timestamp, the level and
// the program's name (stdout stays for what a program answers, e.g. --json).
//
//   zc::log::Init("zerocast-master", "info");       // from --log-level; throws on a bad level
//   zc::log::Info("job {} submitted by {}", id, who);
//
// Events a user acts on are info or above; what happens on every command or rescan is debug.
#pragma once

#include <spdlog/spdlog.h>

#include <string>
#include <utility>

namespace zc::log {

// What --log-level accepts, most verbose first.
inline constexpr const char* kLevelNames = "debug, info, warning, error, off";

// The process's logger, writing to stderr; before Init it is named "zerocast", level info.
spdlog::logger& Logger();
// Names the program and sets the level (one of kLevelNames); throws zc::Error naming `flag`
// when `level` is none of them.
void Init(const std::string& program, const std::string& level,
          const std::string& flag = "--log-level");
// The level for `name` (one of kLevelNames); throws zc::Error naming `flag` otherwise.
spdlog::level::level_enum ParseLevel(const std::string& name, const std::string& flag);

template <class... Args>
void Debug(fmt::format_string<Args...> format, Args&&... args) {
  Logger().debug(format, std::forward<Args>(args)...);
}
template <class... Args>
void Info(fmt::format_string<Args...> format, Args&&... args) {
  Logger().info(format, std::forward<Args>(args)...);
}
template <class... Args>
void Warn(fmt::format_string<Args...> format, Args&&... args) {
  Logger().warn(format, std::forward<Args>(args)...);
}
template <class... Args>
void Error(fmt::format_string<Args...> format, Args&&... args) {
  Logger().error(format, std::forward<Args>(args)...);
}

}  // namespace zc::log
