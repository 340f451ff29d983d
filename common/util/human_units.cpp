#include "common/util/human_units.h"

#include <cmath>
#include <cstdio>

#include "common/util/strings.h"

namespace zc {
namespace {

// `value` scaled by powers of 1000 into [1, 1000) with its prefix. Rounding to three digits
// can carry into the next prefix (999.7 k → "1 M"), so the scaled value is rounded first.
std::string WithPrefix(double value, const char* const* prefixes, int count,
                       const char* separator) {
  if (!std::isfinite(value)) return FormatNumber(value);
  const double magnitude = std::fabs(value);
  int p = 0;
  double scaled = magnitude;
  while (p + 1 < count && std::stod(FormatNumber(scaled, 3)) >= 1000.0) {
    scaled /= 1000.0;
    ++p;
  }
  std::string text = FormatNumber(std::copysign(std::stod(FormatNumber(scaled, 3)), value), 3);
  if (p > 0 || prefixes[0][0] != '\0') text += separator;
  return text + prefixes[p];
}

}  // namespace

std::string FormatSi(double value) {
  static const char* const kPrefixes[] = {"", "k", "M", "G", "T", "P"};
  return WithPrefix(value, kPrefixes, 6, " ");
}

std::string FormatBytes(double bytes) {
  static const char* const kPrefixes[] = {"B", "kB", "MB", "GB", "TB", "PB"};
  return WithPrefix(bytes, kPrefixes, 6, " ");
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return FormatNumber(seconds) + " s";
  if (seconds == 0) return "0 s";
  if (seconds < 0.001) return FormatNumber(seconds * 1e6, 3) + " us";
  if (seconds < 1.0) {
    const std::string ms = FormatNumber(seconds * 1e3, 3);
    if (std::stod(ms) < 1000.0) return ms + " ms";
  }
  if (std::stod(FormatNumber(seconds, 3)) < 60.0) return FormatNumber(seconds, 3) + " s";
  const long long whole = std::llround(seconds);
  if (whole < 3600) return std::to_string(whole / 60) + " min " + std::to_string(whole % 60) + " s";
  const long long minutes = (whole + 30) / 60;
  if (minutes < 24 * 60)
    return std::to_string(minutes / 60) + " h " + std::to_string(minutes % 60) + " min";
  const long long hours = (whole + 1800) / 3600;
  return std::to_string(hours / 24) + " d " + std::to_string(hours % 24) + " h";
}

}  // namespace zc
