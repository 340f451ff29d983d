// Where a volume sits in patient space (DESIGN §3) and the maps between world and voxel
// coordinates that the camera, the ray caster and a farm master's background test share.
//
// World space is RAS millimetres; voxel (i, j, k) has its centre at p = A·(i, j, k)ᵀ + p₀
// (volume/orientation.h; IndexAffine(spacing) for a volume without an orientation). Voxel
// coordinates are q = A⁻¹(p − p₀); the volume's box is q ∈ [−½, n − ½]³. A ray's sample k, at
// o + ω·(k·Δ) in the world, sits at q₀ + dq·k in voxel space with q₀ = A⁻¹(o − p₀) and
// dq = (A⁻¹ω)·Δ: every sample's position, its box test and its cell come from these numbers.
// Shading turns a voxel-space gradient g_q into the world's as A⁻ᵀ·g_q.
#pragma once

#include <array>
#include <cstdint>

#include "common/util/math.h"
#include "common/volume/orientation.h"

namespace zc::render {

struct Ray {
  Vec3d origin;
  Vec3d dir;  // unit length (to rounding)
};

class WorldFrame {
 public:
  WorldFrame() : WorldFrame({1, 1, 1}, volume::IndexAffine({1, 1, 1})) {}
  // dims positive and an affine that passes volume::CheckAffine (checked invariants: readers
  // and the .zcv header validate them).
  WorldFrame(std::array<int64_t, 3> dims, const volume::Affine& affine);

  const std::array<int64_t, 3>& dims() const { return dims_; }
  const volume::Affine& affine() const { return affine_; }
  // The column lengths of A: the spacing along each index axis.
  const std::array<double, 3>& spacing() const { return spacing_; }
  // The box's centre A·(n − 1)/2 + p₀ and half its diagonal |A·n| / 2 (DESIGN §3's c and R).
  Vec3d center() const { return center_; }
  double radius() const { return radius_; }
  Vec3d voxel_box_min() const { return {-0.5, -0.5, -0.5}; }
  Vec3d voxel_box_max() const { return box_max_; }

  Vec3d ToWorld(const Vec3d& q) const {
    return Vec3d{Row(a_[0], q), Row(a_[1], q), Row(a_[2], q)} + p0_;
  }
  Vec3d ToVoxel(const Vec3d& p) const {
    const Vec3d v = p - p0_;
    return {Row(inv_[0], v), Row(inv_[1], v), Row(inv_[2], v)};
  }
  Vec3d VoxelDirection(const Vec3d& w) const {
    return {Row(inv_[0], w), Row(inv_[1], w), Row(inv_[2], w)};
  }
  // A⁻ᵀ·g: a gradient in voxel coordinates (per index step) as one in world units (per mm).
  Vec3d WorldGradient(const Vec3d& g) const {
    return {inv_[0].x * g.x + inv_[1].x * g.y + inv_[2].x * g.z,
            inv_[0].y * g.x + inv_[1].y * g.y + inv_[2].y * g.z,
            inv_[0].z * g.x + inv_[1].z * g.y + inv_[2].z * g.z};
  }

 private:
  static double Row(const Vec3d& r, const Vec3d& v) { return r.x * v.x + r.y * v.y + r.z * v.z; }
  std::array<int64_t, 3> dims_{};
  volume::Affine affine_{};
  Vec3d a_[3], inv_[3];  // rows of A and of A⁻¹
  Vec3d p0_;
  std::array<double, 3> spacing_{};
  Vec3d center_, box_max_;
  double radius_ = 0;
};

// A world ray's samples in voxel coordinates: sample k sits at q0 + dq·k (k·Δ along the ray).
// As a Ray with direction dq, SampleIndexRange(AsRay(), voxel_box_min(), voxel_box_max(), 1)
// finds exactly the samples whose coordinates lie in the box.
struct VoxelRay {
  Vec3d q0, dq;
  Ray AsRay() const { return {q0, dq}; }
};
inline VoxelRay ToVoxelRay(const WorldFrame& frame, const Ray& ray, double delta) {
  return {frame.ToVoxel(ray.origin), frame.VoxelDirection(ray.dir) * delta};
}

}  // namespace zc::render
