#include "common/render/voxel_frame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace zc::render {
namespace {

// A ray's voxel coordinates are DESIGN §3's q = A⁻¹(p − p₀) = p / s − ½ at its samples
// p = o + k·Δ·ω, to rounding; and the gradient matrix is A⁻ᵀ / 2 = diag(1 / (2·s)).
TEST(VoxelFrame, RaysBecomeVoxelCoordinatesOfTheirSamples) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-50, 50), sp(0.2, 3);
  for (int r = 0; r < 200; ++r) {
    const std::array<double, 3> s{sp(rng), sp(rng), sp(rng)};
    const double delta = sp(rng);
    const VoxelFrame frame(s, delta);
    const Ray ray{{u(rng), u(rng), u(rng)}, Normalize(Vec3d{u(rng), u(rng), u(rng)})};
    const RayCoords rc = frame.CoordsOf(ray);
    for (int64_t k : {0, 1, 7, 300}) {
      const Vec3d p = SamplePoint(ray, k, delta);
      for (int a = 0; a < 3; ++a) {
        const double q = rc.q0[a] + static_cast<double>(k) * rc.dq[a];
        EXPECT_NEAR(q, p[a] / s[a] - 0.5, 1e-9 * (1 + std::abs(p[a] / s[a])));
        EXPECT_EQ(rc.inv_dq[a], 1.0 / rc.dq[a]);
      }
    }
    const auto& m = frame.gradient_matrix();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        EXPECT_EQ(m[3 * i + j], i == j ? static_cast<float>(1.0 / (2.0 * s[i])) : 0.0f);
  }
}

}  // namespace
}  // namespace zc::render
