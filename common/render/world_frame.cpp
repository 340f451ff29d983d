#include "common/render/world_frame.h"

#include "common/util/check.h"

namespace zc::render {

WorldFrame::WorldFrame(std::array<int64_t, 3> dims, const volume::Affine& affine)
    : dims_(dims), affine_(affine) {
  volume::CheckAffine(affine, "world frame");
  for (int r = 0; r < 3; ++r) {
    ZC_CHECK(dims[r] > 0);
    a_[r] = {affine[r * 4 + 0], affine[r * 4 + 1], affine[r * 4 + 2]};
    p0_[r] = affine[r * 4 + 3];
  }
  // A⁻¹ by cofactors, in double.
  const Vec3d c0{a_[0].x, a_[1].x, a_[2].x}, c1{a_[0].y, a_[1].y, a_[2].y},
      c2{a_[0].z, a_[1].z, a_[2].z};
  const Vec3d r0 = Cross(c1, c2), r1 = Cross(c2, c0), r2 = Cross(c0, c1);
  const double det = Dot(c0, r0);
  ZC_CHECK(det != 0 && std::isfinite(det));
  inv_[0] = r0 / det;
  inv_[1] = r1 / det;
  inv_[2] = r2 / det;
  spacing_ = volume::ColumnLengths(affine);
  const Vec3d n{static_cast<double>(dims[0]), static_cast<double>(dims[1]),
                static_cast<double>(dims[2])};
  center_ = ToWorld((n - Vec3d{1, 1, 1}) * 0.5);
  radius_ = Length(Vec3d{Row(a_[0], n), Row(a_[1], n), Row(a_[2], n)}) / 2;
  box_max_ = n - Vec3d{0.5, 0.5, 0.5};
}

}  // namespace zc::render
