#include "common/render/camera.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "common/util/check.h"

namespace zc::render {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr int64_t kMaxSampleIndex = int64_t{1} << 52;  // k·Δ stays exact in k

std::string Num(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

int64_t ClampIndexGuess(double g) {
  if (!(g > 0)) return 0;  // also NaN
  if (g >= static_cast<double>(kMaxSampleIndex)) return kMaxSampleIndex;
  return static_cast<int64_t>(g);
}

// Smallest k in [0, kMaxSampleIndex] with pred(k), or kMaxSampleIndex + 1 when there is none;
// pred must be monotone (false, then true). Gallops from `guess`, then bisects.
template <typename Pred>
int64_t FirstTrue(const Pred& pred, int64_t guess) {
  guess = std::clamp<int64_t>(guess, 0, kMaxSampleIndex);
  int64_t lo = 0, hi = 0;  // pred(lo) false or lo == -1; pred(hi) true or hi == max + 1
  int64_t step = 1;
  if (pred(guess)) {
    hi = guess;
    while (true) {
      const int64_t probe = hi - step;
      if (probe < 0) {
        lo = -1;
        break;
      }
      if (!pred(probe)) {
        lo = probe;
        break;
      }
      hi = probe;
      step *= 2;
    }
  } else {
    lo = guess;
    while (true) {
      const int64_t probe = lo + step;
      if (probe > kMaxSampleIndex) {
        hi = kMaxSampleIndex + 1;
        break;
      }
      if (pred(probe)) {
        hi = probe;
        break;
      }
      lo = probe;
      step *= 2;
    }
  }
  while (hi - lo > 1) {
    const int64_t mid = lo + (hi - lo) / 2;
    if (pred(mid)) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  return hi;
}

}  // namespace

void ValidateCameraParams(const CameraParams& p) {
  if (!std::isfinite(p.azimuth_deg))
    throw Error("--azimuth " + Num(p.azimuth_deg) + " must be a finite number of degrees");
  if (!(p.elevation_deg >= -90.0 && p.elevation_deg <= 90.0))
    throw Error("--elevation " + Num(p.elevation_deg) + " must be within [-90, 90]");
  if (!(p.zoom > 0) || !std::isfinite(p.zoom))
    throw Error("--zoom " + Num(p.zoom) + " must be a positive finite number");
  if (p.perspective_fov_deg != 0 && !(p.perspective_fov_deg > 0 && p.perspective_fov_deg < 180))
    throw Error("--perspective " + Num(p.perspective_fov_deg) +
                " must be a field of view within (0, 180) degrees");
}

namespace {

constexpr NamedView kViews[] = {{"anterior", 0, 0}, {"posterior", 180, 0}, {"left", 90, 0},
                                {"right", 270, 0},  {"superior", 180, 90}, {"inferior", 0, -90}};

}  // namespace

std::span<const NamedView> NamedViews() {
  return kViews;
}

void ApplyView(const std::string& name, CameraParams* params) {
  std::string names;
  for (const NamedView& v : kViews) {
    if (name == v.name) {
      params->azimuth_deg = v.azimuth_deg;
      params->elevation_deg = v.elevation_deg;
      return;
    }
    names += std::string(names.empty() ? "" : ", ") + v.name;
  }
  throw Error("--view '" + name + "' is not a view (" + names + ")");
}

std::string ViewName(const CameraParams& params) {
  for (const NamedView& v : kViews)
    if (params.azimuth_deg == v.azimuth_deg && params.elevation_deg == v.elevation_deg)
      return v.name;
  return "";
}

Camera::Camera(const CameraParams& params, const WorldFrame& frame, int width, int height)
    : params_(params), frame_(frame), width_(width), height_(height) {
  ValidateCameraParams(params);
  if (width <= 0 || height <= 0)
    throw Error("--size " + std::to_string(width) + "x" + std::to_string(height) +
                " must be positive");
  const Vec3d center = frame_.center();
  const double radius = frame_.radius();

  const double theta = params.azimuth_deg * kDegToRad;
  const double phi = params.elevation_deg * kDegToRad;
  const double cos_phi = std::cos(phi);
  d_ = {std::sin(theta) * cos_phi, -std::cos(theta) * cos_phi, -std::sin(phi)};
  if (std::abs(cos_phi) < 1e-9) {
    r_ = {-std::cos(theta), -std::sin(theta), 0.0};
  } else {
    r_ = Normalize(Cross(d_, Vec3d{0, 0, 1}));
  }
  u_ = Cross(r_, d_);

  const double min_dim = static_cast<double>(std::min(width, height));
  if (perspective()) {
    const double half_fov = 0.5 * params.perspective_fov_deg * kDegToRad;
    scale_ = 2 * std::tan(half_fov) / min_dim;
    eye_ = center - d_ * ((radius / std::sin(half_fov)) / params.zoom);
  } else {
    const double h = radius / params.zoom;
    scale_ = 2 * h / min_dim;
    plane_base_ = center - d_ * (2 * radius);
  }
}

Ray Camera::PixelRay(int x, int y) const {
  const double a = ((x + 0.5) - width_ / 2.0) * scale_;
  const double b = (height_ / 2.0 - (y + 0.5)) * scale_;
  if (perspective()) return {eye_, Normalize((d_ + r_ * a) + u_ * b)};
  return {(plane_base_ + r_ * a) + u_ * b, d_};
}

bool IntersectBox(const Ray& ray, const Vec3d& lo, const Vec3d& hi, double* t0, double* t1) {
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    ZC_CHECK(lo[i] <= hi[i]);
    const double o = ray.origin[i], w = ray.dir[i];
    if (w == 0) {
      if (!(o >= lo[i] && o <= hi[i])) return false;
      continue;
    }
    double ta = (lo[i] - o) / w, tb = (hi[i] - o) / w;
    if (ta > tb) std::swap(ta, tb);
    t_near = std::max(t_near, ta);
    t_far = std::min(t_far, tb);
  }
  if (!(t_near <= t_far)) return false;
  *t0 = t_near;
  *t1 = t_far;
  return true;
}

int64_t FirstSampleIndex(double t_enter, double delta) {
  ZC_CHECK(delta > 0);
  return ClampIndexGuess(std::ceil(std::max(t_enter, 0.0) / delta));
}

int64_t LastSampleIndex(double t_exit, double delta) {
  ZC_CHECK(delta > 0);
  if (t_exit < 0) return -1;
  return ClampIndexGuess(std::floor(t_exit / delta));
}

SampleRange SampleIndexRange(const Ray& ray, const Vec3d& lo, const Vec3d& hi, double delta) {
  ZC_CHECK(delta > 0 && std::isfinite(delta));
  SampleRange range{0, kMaxSampleIndex};
  for (int i = 0; i < 3; ++i) {
    ZC_CHECK(lo[i] <= hi[i]);
    const double o = ray.origin[i], w = ray.dir[i];
    ZC_CHECK(std::isfinite(o) && std::isfinite(w));
    if (w == 0) {  // o + 0·t == o for every sample
      if (!(o >= lo[i] && o <= hi[i])) return {};
      continue;
    }
    auto coord = [&](int64_t k) { return o + w * (static_cast<double>(k) * delta); };
    // Plane crossed first going along the ray, and plane crossed last.
    const double enter_plane = w > 0 ? lo[i] : hi[i];
    const double exit_plane = w > 0 ? hi[i] : lo[i];
    auto entered = [&](int64_t k) { return w > 0 ? coord(k) >= lo[i] : coord(k) <= hi[i]; };
    auto exited = [&](int64_t k) { return w > 0 ? coord(k) > hi[i] : coord(k) < lo[i]; };
    // Guesses (FirstTrue finds the exact indices from them): one division, not four.
    const double inv = 1.0 / (w * delta);
    const int64_t first = FirstTrue(entered, ClampIndexGuess(std::ceil((enter_plane - o) * inv)));
    const int64_t past = FirstTrue(exited, ClampIndexGuess(std::floor((exit_plane - o) * inv) + 1));
    range.first = std::max(range.first, first);
    range.last = std::min(range.last, past - 1);
    if (range.empty()) return {};
  }
  ZC_CHECK(InsideBox(SamplePoint(ray, range.first, delta), lo, hi));
  ZC_CHECK(InsideBox(SamplePoint(ray, range.last, delta), lo, hi));
  return range;
}

}  // namespace zc::render
