// A bound on the log lines one peer can cause (issue 23, item 9: a worker's error messages
// were logged without limit, 20 MB in 8 s). Each peer may cause `burst` lines per `window`;
// the rest are counted, and the first line of the next window says how many were left out.
//
//   if (auto prefix = peer.log_limit.Admit(Clock::now())) log(*prefix + line);
#pragma once

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>

namespace zc::master {

class LogLimit {
 public:
  using Clock = std::chrono::steady_clock;
  explicit LogLimit(size_t burst = 10, std::chrono::seconds window = std::chrono::seconds(10))
      : burst_(burst), window_(window) {}

  // Whether a line may be logged now: nullopt if not (it is counted), else a prefix for it,
  // naming the lines left out since the last one logged ("" when none were).
  std::optional<std::string> Admit(Clock::time_point now) {
    if (now - window_start_ >= window_) {
      window_start_ = now;
      lines_ = 0;
    }
    if (lines_ >= burst_) {
      ++suppressed_;
      return std::nullopt;
    }
    ++lines_;
    std::string prefix;
    if (suppressed_ > 0) prefix = "(" + std::to_string(suppressed_) + " similar lines left out) ";
    suppressed_ = 0;
    return prefix;
  }

  // A peer's text as it goes into a line: at most this many bytes.
  static constexpr size_t kMaxLineBytes = 1000;
  static std::string Clip(const std::string& text) {
    return text.size() <= kMaxLineBytes ? text : text.substr(0, kMaxLineBytes) + "...";
  }

 private:
  size_t burst_;
  Clock::duration window_;
  Clock::time_point window_start_{};
  size_t lines_ = 0, suppressed_ = 0;
};

}  // namespace zc::master
