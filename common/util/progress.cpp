#include "common/util/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace zc {

ProgressBar::ProgressBar(std::string label, int64_t total, bool enabled)
    : label_(std::move(label)),
      total_(std::max<int64_t>(1, total)),
      active_(enabled && isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() {
  Finish();
}

void ProgressBar::Advance(int64_t n) {
  if (!active_) return;
  std::lock_guard lock(mutex_);
  done_ += n;
  Draw(false);
}

void ProgressBar::Set(int64_t done) {
  if (!active_) return;
  std::lock_guard lock(mutex_);
  done_ = done;
  Draw(false);
}

void ProgressBar::Finish() {
  if (!active_) return;
  std::lock_guard lock(mutex_);
  done_ = total_;
  Draw(true);
  std::fputc('\n', stderr);
  active_ = false;
}

void ProgressBar::Draw(bool force) {
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const double frac =
      std::clamp(static_cast<double>(done_) / static_cast<double>(total_), 0.0, 1.0);
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const int width = 30;
  const int filled = static_cast<int>(frac * width);
  std::string bar(filled, '#');
  bar.resize(width, '.');
  char eta[32] = "";
  if (frac > 0.01 && frac < 1.0)
    std::snprintf(eta, sizeof eta, " ETA %.0fs", elapsed * (1.0 - frac) / frac);
  std::fprintf(stderr, "\r%s [%s] %3.0f%% %.1fs%s   ", label_.c_str(), bar.c_str(), frac * 100.0,
               elapsed, eta);
  std::fflush(stderr);
}

}  // namespace zc
