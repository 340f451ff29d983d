#include "common/render/voxel_frame.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace zc::render {
namespace {

// An oblique affine: a random rotation times diag(s), and an offset.
volume::Affine RandomAffine(std::mt19937& rng, const std::array<double, 3>& s) {
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> off(-80, 80);
  double w = g(rng), x = g(rng), y = g(rng), z = g(rng);
  const double len = std::sqrt(w * w + x * x + y * y + z * z);
  w /= len, x /= len, y /= len, z /= len;
  const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  volume::Affine m{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[i * 4 + j] = r[i][j] * s[j];
    m[i * 4 + 3] = off(rng);
  }
  m[15] = 1;
  return m;
}

// A ray's voxel coordinates are docs/design.md §3's q = A⁻¹(p − p₀) at its samples p = o + k·Δ·ω,
// to rounding, the box is [−½, n − ½]³, and the gradient matrix is A⁻ᵀ / 2: M·Aᵀ = I / 2 (for an
// unoriented volume diag(1 / (2·s))), for oblique affines with anisotropic spacing as well.
TEST(VoxelFrame, RaysBecomeVoxelCoordinatesOfTheirSamples) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-50, 50), sp(0.2, 3);
  for (int r = 0; r < 200; ++r) {
    const std::array<double, 3> s{sp(rng), sp(rng), sp(rng)};
    const std::array<int64_t, 3> dims{7, 30, 12};
    const bool oblique = r % 2 == 1;
    const volume::Affine affine = oblique ? RandomAffine(rng, s) : volume::IndexAffine(s);
    const WorldFrame world(dims, affine);
    const double delta = sp(rng);
    const VoxelFrame frame(world, delta);
    EXPECT_EQ(frame.box_min(), (Vec3d{-0.5, -0.5, -0.5}));
    EXPECT_EQ(frame.box_max(), (Vec3d{6.5, 29.5, 11.5}));
    const Ray ray{{u(rng), u(rng), u(rng)}, Normalize(Vec3d{u(rng), u(rng), u(rng)})};
    const RayCoords rc = frame.CoordsOf(ray);
    for (int64_t k : {0, 1, 7, 300}) {
      const Vec3d p = SamplePoint(ray, k, delta);
      // p = A·q + p₀, solved the long way: A's columns are s_j times orthonormal ones.
      for (int a = 0; a < 3; ++a) {
        double q = 0;
        for (int i = 0; i < 3; ++i) q += affine[i * 4 + a] * (p[i] - affine[i * 4 + 3]);
        q /= s[a] * s[a];
        const double got = rc.q0[a] + static_cast<double>(k) * rc.dq[a];
        EXPECT_NEAR(got, q, 1e-9 * (1 + std::abs(q)));
        EXPECT_EQ(rc.inv_dq[a], 1.0 / rc.dq[a]);
        if (!oblique) {
          EXPECT_NEAR(got, p[a] / s[a] - 0.5, 1e-9 * (1 + std::abs(q)));
        }
      }
    }
    const auto& m = frame.gradient_matrix();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double mat = 0;  // (M·Aᵀ)_ij
        for (int c = 0; c < 3; ++c) mat += double(m[3 * i + c]) * affine[j * 4 + c];
        EXPECT_NEAR(mat, i == j ? 0.5 : 0.0, 1e-6) << i << "," << j;
        if (oblique) continue;
        if (i == j) {
          EXPECT_NEAR(m[3 * i + j], 1.0 / (2.0 * s[i]), 1e-7 / s[i]);
        } else {
          EXPECT_EQ(m[3 * i + j], 0.0f);
        }
      }
  }
}

}  // namespace
}  // namespace zc::render
