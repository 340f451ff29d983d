#include "common/render/presets.h"

#include <charconv>
#include <cmath>

#include "common/util/check.h"

namespace zc::render {
namespace {

std::string Num(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

// Where the foreground starts (t) and where its bright end is (hi), t < hi <= value_max.
struct Foreground {
  double t, hi;
};

Foreground FindForeground(const VolumeStats& s) {
  const double range = s.value_max - s.value_min;
  const Foreground fallback{s.value_min + 0.25 * range, s.value_max};
  const size_t bins = s.histogram.size();
  if (bins < 2) return fallback;
  auto edge = [&](double x) { return s.value_min + range * x / static_cast<double>(bins); };

  double total = 0, total_moment = 0;
  for (size_t i = 0; i < bins; ++i) {
    total += static_cast<double>(s.histogram[i]);
    total_moment += static_cast<double>(i) * static_cast<double>(s.histogram[i]);
  }
  // Otsu on bin indices (bins are uniform, so this is Otsu on values). Empty bins leave the
  // variance bit-identical, so a plateau is a contiguous run of exactly equal maxima.
  double best = -1, w0 = 0, moment0 = 0;
  size_t plateau_first = 0, plateau_last = 0;
  for (size_t k = 0; k + 1 < bins; ++k) {
    w0 += static_cast<double>(s.histogram[k]);
    moment0 += static_cast<double>(k) * static_cast<double>(s.histogram[k]);
    const double w1 = total - w0;
    if (w0 == 0 || w1 == 0) continue;
    const double diff = moment0 / w0 - (total_moment - moment0) / w1;
    const double variance = w0 * w1 * diff * diff;
    if (variance > best) {
      best = variance;
      plateau_first = plateau_last = k;
    } else if (variance == best && k == plateau_last + 1) {
      plateau_last = k;
    }
  }
  if (best < 0) return fallback;  // all voxels in one bin
  const double t = edge(0.5 * static_cast<double>(plateau_first + plateau_last) + 1);

  // 99.5th percentile of the voxels above the threshold (bins after the plateau).
  double foreground = 0;
  for (size_t i = plateau_last + 1; i < bins; ++i)
    foreground += static_cast<double>(s.histogram[i]);
  const double target = 0.995 * foreground;
  double hi = s.value_max, cumulative = 0;
  for (size_t i = plateau_last + 1; i < bins; ++i) {
    const double count = static_cast<double>(s.histogram[i]);
    if (count > 0 && cumulative + count >= target) {
      hi = edge(static_cast<double>(i) + (target - cumulative) / count);
      break;
    }
    cumulative += count;
  }
  if (!(hi > t) || hi > s.value_max) hi = s.value_max;
  return {t, hi};
}

TransferFunction Constant(const VolumeStats& s, const std::string& source) {
  return TransferFunction({{s.value_min, 0.8, 0.8, 0.8, 0.02}}, {}, source);
}

TransferFunction Auto(const VolumeStats& s) {
  if (!(s.value_max > s.value_min)) return Constant(s, "preset 'auto'");
  const auto [t, hi] = FindForeground(s);
  const double w = hi - t;
  return TransferFunction({{t, 0.25, 0.12, 0.06, 0.0},
                           {t + 0.25 * w, 0.6, 0.35, 0.2, 0.02},
                           {t + 0.6 * w, 0.9, 0.7, 0.5, 0.06},
                           {hi, 1.0, 0.95, 0.85, 0.15}},
                          {}, "preset 'auto'");
}

TransferFunction Mri(const VolumeStats& s) {
  if (!(s.value_max > s.value_min)) return Constant(s, "preset 'mri'");
  const auto [t, hi] = FindForeground(s);
  const double w = hi - t;
  return TransferFunction(
      {{t, 0.0, 0.0, 0.0, 0.0}, {t + 0.5 * w, 0.55, 0.55, 0.55, 0.05}, {hi, 1.0, 1.0, 1.0, 0.3}},
      {}, "preset 'mri'");
}

TransferFunction CtSkin() {
  return TransferFunction({{-1000, 0.0, 0.0, 0.0, 0.0},
                           {-600, 0.6, 0.35, 0.25, 0.0},
                           {-400, 0.85, 0.6, 0.48, 0.12},
                           {-100, 0.93, 0.72, 0.6, 0.35},
                           {200, 0.95, 0.78, 0.68, 0.45},
                           {300, 0.98, 0.93, 0.85, 0.6},
                           {1500, 1.0, 1.0, 0.97, 0.8}},
                          {}, "preset 'ct-skin'");
}

TransferFunction CtBone() {
  return TransferFunction({{150, 0.6, 0.4, 0.3, 0.0},
                           {300, 0.9, 0.85, 0.75, 0.25},
                           {700, 1.0, 0.98, 0.92, 0.6},
                           {1500, 1.0, 1.0, 1.0, 0.85}},
                          {}, "preset 'ct-bone'");
}

}  // namespace

std::vector<std::string> PresetNames() {
  return {"auto", "ct-bone", "ct-skin", "mri"};
}

TransferFunction Preset(const std::string& name, const VolumeStats& stats) {
  if (!std::isfinite(stats.value_min) || !std::isfinite(stats.value_max) ||
      stats.value_min > stats.value_max)
    throw Error("preset '" + name + "': invalid volume value range [" + Num(stats.value_min) +
                ", " + Num(stats.value_max) + "]");
  if (name == "auto") return Auto(stats);
  if (name == "ct-bone") return CtBone();
  if (name == "ct-skin") return CtSkin();
  if (name == "mri") return Mri(stats);
  std::string valid;
  for (const auto& n : PresetNames()) valid += (valid.empty() ? "" : ", ") + n;
  throw Error("unknown transfer-function preset '" + name + "' (valid: " + valid +
              ", or a .json file)");
}

double ForegroundThreshold(const VolumeStats& stats) {
  return FindForeground(stats).t;
}

}  // namespace zc::render
