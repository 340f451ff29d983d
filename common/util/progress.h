// A terminal progress bar on stderr, drawn only when stderr is a terminal. Each draw rewrites
// the line and clears what a longer previous one left; the bar ends with Finish (100%), with
// End("cancelled") as it stands, or, destroyed without either, by clearing its line.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>

namespace zc {

// The bar's text for `done` of `total` after `elapsed` seconds: label, bar, percentage,
// elapsed time and, when known, "ETA 12s" (negative eta: unknown) or the `outcome` in its
// place. No control characters.
std::string ProgressLine(const std::string& label, int64_t done, int64_t total, double elapsed,
                         double eta_seconds, const std::string& outcome = "");

class ProgressBar {
 public:
  // `enabled` false (or stderr not a terminal) makes every call a no-op.
  ProgressBar(std::string label, int64_t total, bool enabled = true);
  // Into `out`, drawn whether or not it is a terminal (for tests).
  ProgressBar(std::string label, int64_t total, std::FILE* out);
  ~ProgressBar();
  void Advance(int64_t n = 1);  // thread-safe
  // `eta_seconds`: the caller's estimate (a farm's master knows which tiles cost nothing);
  // none: the bar's own, from the rate of `done` so far. Thread-safe.
  void Set(int64_t done, std::optional<double> eta_seconds = std::nullopt);
  void Finish();
  // The line as it stands with `outcome` ("cancelled", "failed") where the ETA was.
  void End(const std::string& outcome);

 private:
  void Draw(bool force, const std::string& outcome = "");
  std::string label_;
  int64_t total_;
  int64_t done_ = 0;
  std::optional<double> eta_;
  std::FILE* out_;
  bool active_;
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace zc
