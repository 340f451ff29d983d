#include "client/sequence.h"

#include <cmath>
#include <cstdio>

#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::client {
namespace {

constexpr long kMaxFrames = 100000;

// The one integer conversion of a numbered pattern: its position and length, or npos when
// there is none; throws on any other conversion.
std::pair<size_t, size_t> FindFrameNumber(const std::string& pattern) {
  size_t found = std::string::npos, length = 0;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') continue;
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      ++i;
      continue;
    }
    size_t j = i + 1;
    if (j < pattern.size() && pattern[j] == '0') ++j;
    while (j < pattern.size() && pattern[j] >= '0' && pattern[j] <= '9' && j - i < 4) ++j;
    if (j >= pattern.size() || pattern[j] != 'd' || found != std::string::npos)
      throw Error("-o '" + pattern +
                  "': a sequence's file name takes one frame number, %d or %04d (write %% for "
                  "a '%' character)");
    found = i;
    length = j + 1 - i;
    i = j;
  }
  return {found, length};
}

}  // namespace

std::vector<double> SequenceAzimuths(const std::string& azimuth_arg, int orbit) {
  const std::vector<std::string> parts = Split(azimuth_arg, ':');
  if (orbit < 0 || orbit > kMaxFrames)
    throw Error("--orbit: a number of frames from 1 to " + std::to_string(kMaxFrames));
  if (parts.size() == 1) {
    const double a0 = ParseDouble(parts[0], "--azimuth");
    if (orbit <= 1) return {a0};
    std::vector<double> out;
    for (int i = 0; i < orbit; ++i) out.push_back(a0 + 360.0 * i / orbit);
    return out;
  }
  if (parts.size() != 3)
    throw Error("--azimuth '" + azimuth_arg + "': one angle A, or a range A0:A1:STEP");
  if (orbit != 0) throw Error("--orbit and an --azimuth range both ask for a sequence: give one");
  const double a0 = ParseDouble(parts[0], "--azimuth A0"),
               a1 = ParseDouble(parts[1], "--azimuth A1"),
               step = ParseDouble(parts[2], "--azimuth STEP");
  if (!(step != 0) || (a1 - a0) * step < 0)
    throw Error("--azimuth '" + azimuth_arg + "': STEP must be non-zero and lead from A0 to A1");
  // Frames at a0 + i·step while they do not pass a1 (by more than rounding).
  const double n = std::floor((a1 - a0) / step + 1e-9);
  if (!(n < kMaxFrames)) throw Error("--azimuth '" + azimuth_arg + "': more than 100000 frames");
  std::vector<double> out;
  for (int i = 0; i <= static_cast<int>(n); ++i) out.push_back(a0 + step * i);
  return out;
}

std::string SequenceOutput::FrameFile(int index) const {
  const auto [at, length] = FindFrameNumber(pattern);
  char number[32];
  std::snprintf(number, sizeof number, pattern.substr(at, length).c_str(), index);
  std::string out;
  for (size_t i = 0; i < pattern.size(); ++i) {
    if (i == at) {
      out += number;
      i += length - 1;
    } else if (pattern[i] == '%' && i + 1 < pattern.size() && pattern[i + 1] == '%') {
      out += '%';
      ++i;
    } else {
      out += pattern[i];
    }
  }
  return out;
}

SequenceOutput SequenceOutputFor(const std::string& output, int frames) {
  SequenceOutput out{output, EndsWith(ToLower(output), ".gif")};
  if (out.animation) return out;
  if (FindFrameNumber(output).first == std::string::npos)
    throw Error("-o '" + output + "': " + std::to_string(frames) +
                " frames need a frame number in the file name (frames/f_%04d.png) or one .gif");
  return out;
}

}  // namespace zc::client
