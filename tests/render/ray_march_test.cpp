#include "common/render/ray_march.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "tests/render/render_test_util.h"
#include "tests/support/test_volumes.h"

namespace zc::render {
namespace {

using test::Render;
using test::Request;
using volume::VoxelType;

// docs/design.md §3's shading of an opaque surface: in a linear field v = a·i + b·j + c·k the
// central differences are (2a, 2b, 2c) everywhere inside, so a sample's world gradient is (a / sx,
// b / sy, c / sz) and the pixel is Blinn–Phong of that normal with the headlight, for anisotropic
// spacing too (the gradient matrix), one ray at a time and in packets.
TEST(RayMarch, ShadesWithTheInterpolatedCentralDifferencesInWorldUnits) {
  struct Case {
    double a, b, c;
    std::array<double, 3> spacing;
    double azimuth, elevation;
  };
  // Views looking up the field (ω·g > 0): rays enter where it is below the threshold.
  for (const Case& k : {Case{3, 1, 2, {1, 1, 1}, 160, 10}, Case{-2, 4, 1, {0.5, 1, 2}, 160, 30},
                        Case{0, 0, 5, {1, 1, 1}, 180, -60}}) {
    auto v = zc::test::MakeVolume(
        {40, 40, 40}, VoxelType::kF32, [&](int64_t i, int64_t j, int64_t l, int) {
          return 1000 + k.a * double(i) + k.b * double(j) + k.c * double(l);
        });
    v.spacing = k.spacing;
    const DenseSource src(v);
    // Transparent below 1000 + 20·(a + b + c) — a plane through the volume's middle, where
    // the middle pixels' rays meet it, far from the faces (whose clamping bends gradients) —
    // opaque from there, (0.8, 0.6, 0.4) throughout (the table interpolates between entries).
    const double threshold = 1000 + 20 * (k.a + k.b + k.c);
    auto tf = TransferFunction({{0, 0.8, 0.6, 0.4, 0},
                                {threshold - 1e-3, 0.8, 0.6, 0.4, 0},
                                {threshold, 0.8, 0.6, 0.4, 1},
                                {1e6, 0.8, 0.6, 0.4, 1}},
                               {true, 0.3, 0.7, 0.2, 20});
    auto req = Request(9, 9, tf);
    req.camera = {k.azimuth, k.elevation, 3, 0};
    req.step = 0.25;
    req.alpha = true;  // C = A·colour whatever the samples' opacities add up to
    const Scene scene(src, req);
    const Vec3d d = scene.camera().view_dir();
    const Vec3d g{k.a / k.spacing[0], k.b / k.spacing[1], k.c / k.spacing[2]};
    const double ndotl = std::abs(Dot(g, d)) / std::sqrt(Dot(g, g));
    const double diffuse = 0.3 + 0.7 * ndotl, spec = 0.2 * std::pow(ndotl, 20);
    const double want[3] = {std::min(1.0, 0.8 * diffuse + spec),
                            std::min(1.0, 0.6 * diffuse + spec),
                            std::min(1.0, 0.4 * diffuse + spec)};
    for (const bool one_ray : {true, false}) {
      std::unique_ptr<ScopedOneRayMarchForTesting> march;
      if (one_ray) march = std::make_unique<ScopedOneRayMarchForTesting>();
      const Frame f = Render(src, req, 16, 1);
      for (const int p : {30, 31, 32, 39, 40, 41, 48, 49, 50}) {  // the middle pixels' rays
        const float* px = &f.pixels[static_cast<size_t>(4 * p)];
        ASSERT_GT(px[3], 0.99f) << "pixel " << p;
        for (int ch = 0; ch < 3; ++ch)
          ASSERT_NEAR(px[ch] / px[3], want[ch], 2e-4)
              << "pixel " << p << " channel " << ch << (one_ray ? ", one ray" : ", packets");
      }
    }
  }
}

}  // namespace
}  // namespace zc::render
