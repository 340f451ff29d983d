// The camera of DESIGN §3 and the ray/box arithmetic every renderer must share.
//
// World space is the patient's RAS frame in millimetres (world_frame.h places the volume in
// it): +x the patient's right, +y anterior, +z superior. c is the box centre, R half its
// diagonal. Angles are degrees and are converted as deg * (π / 180).
//
// Basis (double precision): d = (sin θ·cos φ, −cos θ·cos φ, −sin φ) for azimuth θ and elevation
// φ; right r = Normalize(Cross(d, ẑ)), up u = Cross(r, d). When |cos φ| < 1e-9 (straight down or
// up) r = (−cos θ, −sin θ, 0) exactly. Azimuth 0 / elevation 0 is the anterior view: it looks
// along −y (posterior) with r = −x (the patient's right on the image's left) and u = +z;
// azimuth grows right-handedly about +z (90 looks along +x: the patient's left side);
// elevation 90 looks along −z (from above).
//
// Pixel (x, y), row 0 at the top, of a W×H image maps to the plane coordinates
//   a = ((x + 0.5) − W / 2) · scale,  b = (H / 2 − (y + 0.5)) · scale,
// where scale = 2h / min(W, H) with h = R / zoom (orthographic) or scale = 2·tan(FOV/2) / min(W, H)
// (perspective); scale is computed once per camera, a and b with one product each.
//   Orthographic: origin = ((c − d·(2R)) + r·a) + u·b, dir = d (not renormalized).
//   Perspective:  origin = e = c − d·((R / sin(FOV/2)) / zoom), dir = Normalize((d + r·a) + u·b).
#pragma once

#include <array>
#include <cstdint>

#include <span>
#include <string>

#include "common/render/world_frame.h"
#include "common/util/math.h"

namespace zc::render {

struct CameraParams {
  double azimuth_deg = 0;
  double elevation_deg = 0;
  double zoom = 1;
  double perspective_fov_deg = 0;  // 0 = orthographic
};

// Throws zc::Error naming the flag (--azimuth, --elevation, --zoom, --perspective) and the
// value: non-finite azimuth, elevation outside [-90, 90], zoom <= 0 or non-finite, a
// perspective field of view outside (0, 180).
void ValidateCameraParams(const CameraParams& params);

// DESIGN §3's named views (`--view`), the conventions of 3D Slicer's view buttons: anterior
// (0, 0), posterior (180, 0), left (90, 0), right (270, 0), superior (180, 90: anterior at the
// top, the patient's right on the image's right), inferior (0, −90).
struct NamedView {
  const char* name;
  double azimuth_deg, elevation_deg;
};
std::span<const NamedView> NamedViews();
// Sets the azimuth and elevation of `params` to those of the view `name`; zc::Error naming
// --view and the names otherwise.
void ApplyView(const std::string& name, CameraParams* params);
// The named view whose angles `params` has, or "" (for image metadata).
std::string ViewName(const CameraParams& params);

class Camera {
 public:
  // Validates `params` (zc::Error) and the image size (zc::Error naming --size).
  Camera(const CameraParams& params, const WorldFrame& frame, int width, int height);

  Ray PixelRay(int x, int y) const;

  Vec3d view_dir() const { return d_; }
  Vec3d right() const { return r_; }
  Vec3d up() const { return u_; }
  const WorldFrame& frame() const { return frame_; }
  Vec3d center() const { return frame_.center(); }
  double radius() const { return frame_.radius(); }  // R = |A·n| / 2
  bool perspective() const { return params_.perspective_fov_deg != 0; }
  Vec3d eye() const { return eye_; }  // perspective only
  double pixel_scale() const { return scale_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const CameraParams& params() const { return params_; }

 private:
  CameraParams params_;
  WorldFrame frame_;
  Vec3d d_, r_, u_;
  Vec3d plane_base_;  // orthographic: c − d·(2R)
  Vec3d eye_;         // perspective: e
  double scale_ = 0;
  int width_ = 0, height_ = 0;
};

// Slab intersection of the full line through `ray` (t may be negative) with the closed box
// [lo, hi]. A zero direction component (±0) constrains nothing when the origin lies within
// [lo, hi] on that axis (boundaries included, so a ray lying exactly on a face hits) and misses
// otherwise. Per axis, t = (plane − o) / ω (a division, not a reciprocal product). Returns true
// and the interval [*t0, *t1] (t0 <= t1) on a hit, *t0 = -inf / *t1 = +inf when unconstrained.
bool IntersectBox(const Ray& ray, const Vec3d& lo, const Vec3d& hi, double* t0, double* t1);

// Estimates from slab parameters, before verification: ceil(max(t_enter, 0) / delta) and
// floor(t_exit / delta) (-1 when t_exit < 0), clamped to [-1, 2^52]. They may be off by one
// against the points actually computed; use SampleIndexRange for the exact range.
int64_t FirstSampleIndex(double t_enter, double delta);
int64_t LastSampleIndex(double t_exit, double delta);

// The arithmetic of sample k, which every caster must use so that range and samples agree:
//   t_k = double(k) * delta;  p = origin + dir * t_k  (per component o + ω·t_k, no FMA).
inline Vec3d SamplePoint(const Ray& ray, int64_t k, double delta) {
  return ray.origin + ray.dir * (static_cast<double>(k) * delta);
}
inline bool InsideBox(const Vec3d& p, const Vec3d& lo, const Vec3d& hi) {
  return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
}

struct SampleRange {
  int64_t first = 0, last = -1;  // inclusive; empty when first > last
  bool empty() const { return first > last; }
  int64_t count() const { return empty() ? 0 : last - first + 1; }
};

// Exactly the k >= 0 with InsideBox(SamplePoint(ray, k, delta), lo, hi). Each component of
// SamplePoint is monotone in k (rounding is monotone), so the set is one interval; it is found
// per axis from the slab estimates and corrected by galloping/binary search on the computed
// points, so no sample is missed or invented even for grazing rays. k is searched up to 2^52.
// Works for any sub-box (an octree node) as well as the whole volume.
SampleRange SampleIndexRange(const Ray& ray, const Vec3d& lo, const Vec3d& hi, double delta);

}  // namespace zc::render
