// Where the grid sits in world space, as the sampler sees it (docs/design.md §3): how a ray becomes
// voxel coordinates, and how a gradient in voxel coordinates becomes a world normal. The
// sampler's one view of the volume's index-to-world affine (world_frame.h).
#pragma once

#include <array>

#include "common/render/camera.h"
#include "common/render/world_frame.h"

namespace zc::render {

// Per ray, the voxel coordinates of sample k are q0 + k·dq per axis (double): docs/design.md §3's
// q = A⁻¹(p − p₀) at p = o + k·Δ·ω, as world_frame.h's VoxelRay (q0 = A⁻¹(o − p₀),
// dq = A⁻¹ω·Δ), so that a sample costs no matrix product (equal to it up to rounding). Every
// caster computes them with these very operations.
struct RayCoords {
  double q0[3], dq[3];
  double inv_dq[3];  // 1 / dq: where the ray meets a plane, as a guess (RegionEnd)
  // The ray in voxel space with one unit per sample: SampleIndexRange(AsVoxelRay(),
  // box_min(), box_max(), 1) gives the samples whose coordinates lie in the box.
  Ray AsVoxelRay() const { return {{q0[0], q0[1], q0[2]}, {dq[0], dq[1], dq[2]}}; }
};

class VoxelFrame {
 public:
  // `delta`: the sample spacing Δ along a ray.
  VoxelFrame(const WorldFrame& frame, double delta);

  RayCoords CoordsOf(const Ray& ray) const;

  // The volume's box in voxel coordinates, [−½, n − ½]³.
  const Vec3d& box_min() const { return box_min_; }
  const Vec3d& box_max() const { return box_max_; }

  // A sample's world gradient is M·g, g (per index axis) the trilinear interpolation of the
  // voxels' central differences v(i + 1) − v(i − 1) with the sample's own weights:
  // docs/design.md §3's A⁻ᵀ·g_q with g_q = g / 2, so M = A⁻ᵀ / 2, row by row, in float.
  const std::array<float, 9>& gradient_matrix() const { return gradient_matrix_; }

 private:
  WorldFrame frame_;
  double delta_;
  Vec3d box_min_, box_max_;
  std::array<float, 9> gradient_matrix_{};
};

}  // namespace zc::render
