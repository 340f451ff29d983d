#include "common/render/voxel_frame.h"

namespace zc::render {

VoxelFrame::VoxelFrame(const std::array<double, 3>& spacing, double delta)
    : spacing_(spacing), delta_(delta) {
  for (int a = 0; a < 3; ++a)
    gradient_matrix_[static_cast<size_t>(4 * a)] = static_cast<float>(1.0 / (2.0 * spacing[a]));
}

RayCoords VoxelFrame::CoordsOf(const Ray& ray) const {
  RayCoords rc;
  for (int a = 0; a < 3; ++a) {
    rc.q0[a] = ray.origin[a] / spacing_[a] - 0.5;
    rc.dq[a] = ray.dir[a] * delta_ / spacing_[a];
    rc.inv_dq[a] = 1.0 / rc.dq[a];
  }
  return rc;
}

}  // namespace zc::render
