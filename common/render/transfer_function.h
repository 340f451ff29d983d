// Transfer function (docs/design.md §3 Classification) and the baked table the sampler reads.
//
// File format (JSON):
//   {"points": [[value, r, g, b, alpha], ...], "shade": false,
//    "ambient": 0.3, "diffuse": 0.7, "specular": 0.2, "shininess": 20}
// Values are in data units; r, g, b and alpha lie in [0, 1]; alpha is the opacity of a slab of
// thickness min(spacing). Only "points" is required. "name" and "comment" (strings) are allowed
// as documentation; any other key is refused so that a misspelt key is not silently ignored.
//
// Evaluation: points are sorted by value, stably, so points with equal values keep file order and
// make a step. Evaluate(v) is right-continuous: with j the first point whose value is > v,
//   j == 0 → the first point;  j == n → the last point;  otherwise, with P = points[j−1] and
//   Q = points[j] (P.value <= v < Q.value), f = (v − P.value) / (Q.value − P.value) and each
//   channel is P.c + (Q.c − P.c)·f, clamped to [0, 1].
// So at a step value the later point (in file order) applies, just below it the earlier one;
// points strictly between the first and the last of an equal-value group are never used.
#pragma once

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace zc::render {

struct ControlPoint {
  double value = 0, r = 0, g = 0, b = 0, a = 0;
};

struct ShadingParams {
  bool enabled = false;
  double ambient = 0.3, diffuse = 0.7, specular = 0.2, shininess = 20;
};

class TransferFunction {
 public:
  TransferFunction() = default;
  // Sorts (stably) and validates: at least one point, finite values, colours and alpha in
  // [0, 1], finite non-negative shading coefficients. Throws zc::Error naming `source`.
  TransferFunction(std::vector<ControlPoint> points, ShadingParams shading,
                   const std::string& source = "transfer function");

  // Errors name `source` and the offending key or point ("points[3]"): JSON syntax, wrong
  // types, a point that is not [value, r, g, b, alpha], values out of range or non-finite,
  // no points, unknown keys.
  static TransferFunction FromJson(const std::string& text, const std::string& source);
  // Reads the file (zc::Error naming the path when unreadable), then FromJson.
  static TransferFunction Load(const std::string& path);

  // {r, g, b, alpha} at `value` (see the header comment); NaN maps to {0, 0, 0, 0}.
  std::array<double, 4> Evaluate(double value) const;
  // The same JSON format, numbers written to round-trip exactly.
  std::string ToJson() const;

  const std::vector<ControlPoint>& points() const { return points_; }
  const ShadingParams& shading() const { return shading_; }
  void set_shading(const ShadingParams& s) { shading_ = s; }

 private:
  std::vector<ControlPoint> points_;
  ShadingParams shading_;
};

struct Rgba {
  float r = 0, g = 0, b = 0, a = 0;
};

// Table entry i for interpolation: T[i] and T[i + 1] − T[i] per channel (the very differences
// Lookup computes), so lo + d·f gives Lookup's bits from one 32-byte record.
struct RgbaStep {
  Rgba lo, d;
};

// The table the sampler uses, with opacity corrected for the step. entries + 1 samples at
// v_i = vmin + ((vmax − vmin)·i) / entries (v_entries = vmax exactly), each
//   r, g, b = float(Evaluate(v_i)),
//   a = float(−expm1(step_ratio · log1p(−min(α, 1 − 1e-6)))) = 1 − (1 − α)^step_ratio,
// with step_ratio = Δ / min(spacing). vmax == vmin makes every entry Evaluate(vmin).
//
// Lookup(value), all in float:
//   p = (value − float(vmin)) · inv_width, inv_width = float(entries / (vmax − vmin)) (0 when
//   vmax == vmin); p is clamped to [0, entries] (NaN → 0); i = min(int(p), entries − 1);
//   f = p − float(i); each channel = T[i].c + (T[i+1].c − T[i].c)·f.
class BakedTransferFunction {
 public:
  BakedTransferFunction(const TransferFunction& tf, double value_min, double value_max,
                        double step_ratio, int entries = 4096);

  // What Lookup reads, by value: a sampler's inner loop keeps it in registers.
  struct View {
    float vmin_f, inv_width, entries_f;
    int entries;
    const Rgba* table;
    const RgbaStep* steps;  // entries of them (the last one is T[entries − 1])
    // p = (value − float(vmin)) · inv_width clamped to [0, entries], NaN → 0; monotone.
    float Position(float value) const {
      float p = (value - vmin_f) * inv_width;
      if (!(p >= 0.0f)) p = 0.0f;
      if (p > entries_f) p = entries_f;
      return p;
    }
    // The entry T[i] Lookup starts from (T[i + 1] follows it) and the fraction f.
    const Rgba* Entry(float value, float* f) const {
      const float p = Position(value);
      int i = static_cast<int>(p);
      if (i > entries - 1) i = entries - 1;
      *f = p - static_cast<float>(i);
      return table + i;
    }
  };
  View view() const {
    return {vmin_f_, inv_width_, entries_f_, entries_, table_.data(), steps_.data()};
  }

  float Position(float value) const { return view().Position(value); }
  const Rgba* Entry(float value, float* f) const { return view().Entry(value, f); }

  Rgba Lookup(float value) const {
    float f;
    const Rgba* e = Entry(value, &f);
    const Rgba& lo = e[0];
    const Rgba& hi = e[1];
    return {lo.r + (hi.r - lo.r) * f, lo.g + (hi.g - lo.g) * f, lo.b + (hi.b - lo.b) * f,
            lo.a + (hi.a - lo.a) * f};
  }

  // True iff some table entry that Lookup can read for a value in [lo, hi] has a > 0: entries
  // min(int(p(float(lo))), entries − 1) .. min(int(p(float(hi))) + 1, entries), float() rounding
  // to nearest (beyond ±FLT_MAX: ±inf). p is monotone and so is rounding, so a false answer
  // guarantees Lookup(v).a == 0 for every float v in [lo, hi] and for every float(v) of a double
  // v in [lo, hi]. O(1) through a prefix count. lo > hi (an empty range) is false; a NaN bound
  // is true.
  // Inline: a scene asks it for every region (the head: ~100 k calls, a third of its scene).
  bool AnyVisible(double lo, double hi) const {
    if (std::isnan(lo) || std::isnan(hi)) return true;
    if (lo > hi) return false;
    const auto [first, last] = EntriesRead(lo, hi);
    return visible_prefix_[static_cast<size_t>(last) + 1] -
               visible_prefix_[static_cast<size_t>(first)] >
           0;
  }
  // True iff every table entry AnyVisible(lo, hi) reads has a > 0: then AnyVisible is true for
  // every non-empty range inside [lo, hi]. An empty range or a NaN bound is false.
  bool AllVisible(double lo, double hi) const {
    if (std::isnan(lo) || std::isnan(hi) || lo > hi) return false;
    const auto [first, last] = EntriesRead(lo, hi);
    return visible_prefix_[static_cast<size_t>(last) + 1] -
               visible_prefix_[static_cast<size_t>(first)] ==
           last + 1 - first;
  }

  int entries() const { return entries_; }
  double vmin() const { return vmin_; }
  double vmax() const { return vmax_; }
  double step_ratio() const { return step_ratio_; }
  const std::vector<Rgba>& table() const { return table_; }
  const ShadingParams& shading() const { return shading_; }

 private:
  int entries_;
  double vmin_, vmax_, step_ratio_;
  float vmin_f_, inv_width_, entries_f_;
  std::vector<Rgba> table_;
  std::vector<RgbaStep> steps_;
  std::vector<int32_t> visible_prefix_;  // [k] = entries among [0, k) with a > 0
  // Nearest float, saturating to ±inf beyond the float range (a plain cast would be undefined).
  static float ToFloatNearest(double x) {
    if (x > FLT_MAX) return std::numeric_limits<float>::infinity();
    if (x < -FLT_MAX) return -std::numeric_limits<float>::infinity();
    return static_cast<float>(x);
  }
  // The entries Lookup can read for a value in [lo, hi] (lo <= hi, neither NaN).
  std::pair<int, int> EntriesRead(double lo, double hi) const {
    const float p_lo = Position(ToFloatNearest(lo)), p_hi = Position(ToFloatNearest(hi));
    return {std::min(static_cast<int>(p_lo), entries_ - 1),
            std::min(static_cast<int>(p_hi) + 1, entries_)};
  }
  ShadingParams shading_;
};

}  // namespace zc::render
