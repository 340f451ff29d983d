#include "common/render/voxel_frame.h"

namespace zc::render {

VoxelFrame::VoxelFrame(const WorldFrame& frame, double delta)
    : frame_(frame),
      delta_(delta),
      box_min_(frame.voxel_box_min()),
      box_max_(frame.voxel_box_max()) {
  // Row r of A⁻ᵀ is column r of A⁻¹: the voxel-space direction of the world's axis r.
  for (int r = 0; r < 3; ++r) {
    Vec3d axis{0, 0, 0};
    axis[r] = 1.0;
    const Vec3d column = frame.VoxelDirection(axis);
    for (int c = 0; c < 3; ++c)
      gradient_matrix_[static_cast<size_t>(3 * r + c)] = static_cast<float>(column[c] * 0.5);
  }
}

RayCoords VoxelFrame::CoordsOf(const Ray& ray) const {
  const VoxelRay vr = ToVoxelRay(frame_, ray, delta_);
  RayCoords rc;
  for (int a = 0; a < 3; ++a) {
    rc.q0[a] = vr.q0[a];
    rc.dq[a] = vr.dq[a];
    rc.inv_dq[a] = 1.0 / rc.dq[a];
  }
  return rc;
}

}  // namespace zc::render
