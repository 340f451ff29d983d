#include "common/util/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace zc {

std::string ProgressLine(const std::string& label, int64_t done, int64_t total, double elapsed,
                         double eta_seconds, const std::string& outcome) {
  const double frac = std::clamp(
      static_cast<double>(done) / static_cast<double>(std::max<int64_t>(1, total)), 0.0, 1.0);
  const int width = 30;
  std::string bar(static_cast<size_t>(frac * width), '#');
  bar.resize(width, '.');
  char text[64];
  std::snprintf(text, sizeof text, "] %3.0f%% %.1fs", std::floor(frac * 100.0), elapsed);
  std::string line = label + " [" + bar + text;
  if (!outcome.empty()) {
    line += " " + outcome;
  } else if (eta_seconds >= 0 && frac < 1.0) {
    std::snprintf(text, sizeof text, " ETA %.0fs", std::ceil(eta_seconds));
    line += text;
  }
  return line;
}

ProgressBar::ProgressBar(std::string label, int64_t total, bool enabled)
    : label_(std::move(label)),
      total_(std::max<int64_t>(1, total)),
      out_(stderr),
      active_(enabled && isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::ProgressBar(std::string label, int64_t total, std::FILE* out)
    : label_(std::move(label)),
      total_(std::max<int64_t>(1, total)),
      out_(out),
      active_(true),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() {
  if (!active_) return;
  std::fputs("\r\x1b[K", out_);  // neither finished nor ended: leave no half line behind
  std::fflush(out_);
}

void ProgressBar::Advance(int64_t n) {
  if (!active_) return;
  std::lock_guard lock(mutex_);
  done_ += n;
  Draw(false);
}

void ProgressBar::Set(int64_t done, std::optional<double> eta_seconds) {
  if (!active_) return;
  std::lock_guard lock(mutex_);
  done_ = done;
  eta_ = eta_seconds;
  Draw(false);
}

void ProgressBar::Finish() {
  if (!active_) return;
  std::lock_guard lock(mutex_);
  done_ = total_;
  Draw(true);
  std::fputc('\n', out_);
  std::fflush(out_);
  active_ = false;
}

void ProgressBar::End(const std::string& outcome) {
  if (!active_) return;
  std::lock_guard lock(mutex_);
  Draw(true, outcome);
  std::fputc('\n', out_);
  std::fflush(out_);
  active_ = false;
}

void ProgressBar::Draw(bool force, const std::string& outcome) {
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double frac = static_cast<double>(done_) / static_cast<double>(total_);
  double eta = -1;
  if (eta_)
    eta = *eta_;
  else if (frac > 0.01)
    eta = elapsed * (1.0 - frac) / frac;
  // "\x1b[K" clears the rest of the line: a shorter line leaves nothing of a longer one.
  std::fprintf(out_, "\r%s\x1b[K",
               ProgressLine(label_, done_, total_, elapsed, eta, outcome).c_str());
  std::fflush(out_);
}

}  // namespace zc
