// Where the grid sits in world space, as the sampler sees it (DESIGN §3): how a ray becomes
// voxel coordinates, and how a gradient in voxel coordinates becomes a world normal. The one
// place that knows the grid's orientation; today A = diag(spacing), p₀ = ½·spacing.
#pragma once

#include <array>

#include "common/render/camera.h"

namespace zc::render {

// Per ray, the voxel coordinates of sample k are q0 + k·dq per axis (double): DESIGN §3's
// q = A⁻¹(p − p₀) at p = o + k·Δ·ω, rearranged so that a sample costs no division (equal to it
// up to rounding). Every caster computes them with these very operations.
struct RayCoords {
  double q0[3], dq[3];
  double inv_dq[3];  // 1 / dq: where the ray meets a plane, as a guess (RegionEnd)
};

class VoxelFrame {
 public:
  // `delta`: the sample spacing Δ along a ray.
  VoxelFrame(const std::array<double, 3>& spacing, double delta);

  RayCoords CoordsOf(const Ray& ray) const;

  // A sample's world gradient is M·g, g (per index axis) the trilinear interpolation of the
  // voxels' central differences v(i + 1) − v(i − 1) with the sample's own weights: DESIGN
  // §3's A⁻ᵀ·g_q with g_q = g / 2. M row by row, in float; a general 3×3 (diagonal today:
  // 1 / (2·s) per axis).
  const std::array<float, 9>& gradient_matrix() const { return gradient_matrix_; }

 private:
  std::array<double, 3> spacing_;
  double delta_;
  std::array<float, 9> gradient_matrix_{};
};

}  // namespace zc::render
