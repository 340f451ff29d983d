#include "common/render/transfer_function.h"

#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "common/util/check.h"
#include "common/util/file.h"

namespace zc::render {
namespace {

using nlohmann::json;

std::string Num(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

const char* JsonTypeName(const json& j) {
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  if (j.is_object()) return "an object";
  return "null";
}

void CheckShadingCoefficient(double v, const char* key, const std::string& source) {
  if (!std::isfinite(v) || v < 0)
    throw Error(source + ": \"" + key + "\" " + Num(v) + " must be a non-negative finite number");
}

}  // namespace

TransferFunction::TransferFunction(std::vector<ControlPoint> points, ShadingParams shading,
                                   const std::string& source)
    : points_(std::move(points)), shading_(shading) {
  if (points_.empty()) throw Error(source + ": a transfer function needs at least one point");
  for (size_t i = 0; i < points_.size(); ++i) {
    const ControlPoint& p = points_[i];
    const std::string where = source + ": points[" + std::to_string(i) + "]";
    if (!std::isfinite(p.value)) throw Error(where + ": value " + Num(p.value) + " is not finite");
    const std::pair<const char*, double> channels[] = {
        {"r", p.r}, {"g", p.g}, {"b", p.b}, {"alpha", p.a}};
    for (const auto& [name, v] : channels) {
      if (!(v >= 0 && v <= 1))
        throw Error(where + ": " + name + " " + Num(v) + " is outside [0, 1]");
    }
  }
  CheckShadingCoefficient(shading_.ambient, "ambient", source);
  CheckShadingCoefficient(shading_.diffuse, "diffuse", source);
  CheckShadingCoefficient(shading_.specular, "specular", source);
  CheckShadingCoefficient(shading_.shininess, "shininess", source);
  std::stable_sort(points_.begin(), points_.end(),
                   [](const ControlPoint& a, const ControlPoint& b) { return a.value < b.value; });
}

TransferFunction TransferFunction::FromJson(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for 1e999
    std::string what = e.what();
    if (const size_t pos = what.find("] "); pos != std::string::npos) what = what.substr(pos + 2);
    throw Error(source + ": invalid JSON: " + what);
  }
  if (!j.is_object())
    throw Error(source +
                ": expected a JSON object {\"points\": [[value, r, g, b, alpha], ...]}, "
                "got " +
                JsonTypeName(j));

  ShadingParams shading;
  std::vector<ControlPoint> points;
  bool have_points = false;
  for (const auto& item : j.items()) {
    // Named, not a structured binding: clang before 16 cannot capture a binding in a lambda.
    const std::string& key = item.key();
    const json& val = item.value();
    auto number = [&](double* out) {
      if (!val.is_number())
        throw Error(source + ": \"" + key + "\" must be a number, got " + JsonTypeName(val));
      *out = val.get<double>();
    };
    if (key == "points") {
      if (!val.is_array())
        throw Error(source + ": \"points\" must be an array of [value, r, g, b, alpha], got " +
                    JsonTypeName(val));
      have_points = true;
      for (size_t i = 0; i < val.size(); ++i) {
        const json& p = val[i];
        const std::string where = source + ": points[" + std::to_string(i) + "]";
        if (!p.is_array() || p.size() != 5)
          throw Error(where + ": expected [value, r, g, b, alpha], got " +
                      (p.is_array() ? "an array of " + std::to_string(p.size()) + " elements"
                                    : std::string(JsonTypeName(p))));
        double v[5];
        static const char* const kNames[5] = {"value", "r", "g", "b", "alpha"};
        for (size_t c = 0; c < 5; ++c) {
          if (!p[c].is_number())
            throw Error(where + ": " + kNames[c] + " must be a number, got " + JsonTypeName(p[c]));
          v[c] = p[c].get<double>();
        }
        points.push_back({v[0], v[1], v[2], v[3], v[4]});
      }
    } else if (key == "shade") {
      if (!val.is_boolean())
        throw Error(source + ": \"shade\" must be true or false, got " + JsonTypeName(val));
      shading.enabled = val.get<bool>();
    } else if (key == "ambient") {
      number(&shading.ambient);
    } else if (key == "diffuse") {
      number(&shading.diffuse);
    } else if (key == "specular") {
      number(&shading.specular);
    } else if (key == "shininess") {
      number(&shading.shininess);
    } else if (key == "name" || key == "comment") {
      if (!val.is_string())
        throw Error(source + ": \"" + key + "\" must be a string, got " + JsonTypeName(val));
    } else {
      throw Error(source + ": unknown key \"" + key +
                  "\" (known: points, shade, ambient, diffuse, specular, shininess, name, "
                  "comment)");
    }
  }
  if (!have_points) throw Error(source + ": missing \"points\": [[value, r, g, b, alpha], ...]");
  if (points.empty()) throw Error(source + ": \"points\" is empty; give at least one point");
  return TransferFunction(std::move(points), shading, source);
}

TransferFunction TransferFunction::Load(const std::string& path) {
  return FromJson(ReadFileText(path), path);
}

std::array<double, 4> TransferFunction::Evaluate(double value) const {
  ZC_CHECK(!points_.empty());
  if (std::isnan(value)) return {0, 0, 0, 0};
  const auto it = std::upper_bound(points_.begin(), points_.end(), value,
                                   [](double v, const ControlPoint& p) { return v < p.value; });
  if (it == points_.begin()) return {it->r, it->g, it->b, it->a};
  if (it == points_.end()) {
    const ControlPoint& p = points_.back();
    return {p.r, p.g, p.b, p.a};
  }
  const ControlPoint& p = *(it - 1);
  const ControlPoint& q = *it;
  const double f = (value - p.value) / (q.value - p.value);
  auto lerp = [f](double a, double b) { return std::clamp(a + (b - a) * f, 0.0, 1.0); };
  return {lerp(p.r, q.r), lerp(p.g, q.g), lerp(p.b, q.b), lerp(p.a, q.a)};
}

std::string TransferFunction::ToJson() const {
  std::string out = "{\n  \"points\": [\n";
  for (size_t i = 0; i < points_.size(); ++i) {
    const ControlPoint& p = points_[i];
    out += "    [" + Num(p.value) + ", " + Num(p.r) + ", " + Num(p.g) + ", " + Num(p.b) + ", " +
           Num(p.a) + "]" + (i + 1 < points_.size() ? ",\n" : "\n");
  }
  out += "  ],\n  \"shade\": " + std::string(shading_.enabled ? "true" : "false") + ",\n";
  out += "  \"ambient\": " + Num(shading_.ambient) + ",\n";
  out += "  \"diffuse\": " + Num(shading_.diffuse) + ",\n";
  out += "  \"specular\": " + Num(shading_.specular) + ",\n";
  out += "  \"shininess\": " + Num(shading_.shininess) + "\n}\n";
  return out;
}

BakedTransferFunction::BakedTransferFunction(const TransferFunction& tf, double value_min,
                                             double value_max, double step_ratio, int entries)
    : entries_(entries),
      vmin_(value_min),
      vmax_(value_max),
      step_ratio_(step_ratio),
      shading_(tf.shading()) {
  ZC_CHECK(entries >= 1);
  ZC_CHECK(std::isfinite(value_min) && std::isfinite(value_max) && value_min <= value_max);
  ZC_CHECK(std::abs(value_min) <= FLT_MAX && std::abs(value_max) <= FLT_MAX);
  ZC_CHECK(step_ratio > 0 && std::isfinite(step_ratio));
  vmin_f_ = static_cast<float>(value_min);
  entries_f_ = static_cast<float>(entries);
  const double width = value_max - value_min;
  inv_width_ = width > 0 ? ToFloatNearest(static_cast<double>(entries) / width) : 0.0f;

  table_.resize(static_cast<size_t>(entries) + 1);
  visible_prefix_.assign(table_.size() + 1, 0);
  for (int i = 0; i <= entries; ++i) {
    double v = value_min;
    if (width > 0) v = i == entries ? value_max : value_min + (width * i) / entries;
    const auto c = tf.Evaluate(v);
    const double alpha = std::min(c[3], 1.0 - 1e-6);
    const double corrected = -std::expm1(step_ratio * std::log1p(-alpha));
    Rgba& e = table_[static_cast<size_t>(i)];
    e = {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]),
         static_cast<float>(corrected)};
    visible_prefix_[static_cast<size_t>(i) + 1] =
        visible_prefix_[static_cast<size_t>(i)] + (e.a > 0 ? 1 : 0);
  }
  steps_.resize(static_cast<size_t>(entries));
  for (size_t i = 0; i < steps_.size(); ++i) {
    const Rgba &lo = table_[i], &hi = table_[i + 1];
    steps_[i] = {lo, {hi.r - lo.r, hi.g - lo.g, hi.b - lo.b, hi.a - lo.a}};
  }
}

}  // namespace zc::render
