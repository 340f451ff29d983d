#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <utility>
#include <vector>

#include "common/codec/decode.h"
#include "common/render/ray_caster.h"
#include "tests/render/render_test_util.h"
#include "tests/support/test_volumes.h"

namespace zc::render {
namespace {

using volume::VoxelType;
using zc::test::MakeVolume;
using zc::test::Phantom;

using test::Compress;
using test::Constant;
using test::Render;
using test::Request;

TEST(RayCaster, UniformSlabTransmittanceMatchesCorrectedOpacity) {
  const auto v =
      MakeVolume({8, 20, 8}, VoxelType::kU8, [](int64_t, int64_t, int64_t, int) { return 100.0; });
  const DenseSource src(v);
  for (double step : {0.25, 0.5, 1.0}) {
    auto req = Request(9, 9, Constant(0, 255, 0.05));
    req.step = step;
    req.ert = 1.0;
    req.alpha = true;
    const Frame f = Render(src, req);
    const Scene scene(src, req);
    // Centre pixel: count its samples exactly, then A = 1 - (1 - α')^N with α' for the step.
    const Ray ray = scene.camera().PixelRay(4, 4);
    const WorldFrame& frame = scene.camera().frame();
    const auto range = SampleIndexRange(ToVoxelRay(frame, ray, scene.delta()).AsRay(),
                                        frame.voxel_box_min(), frame.voxel_box_max(), 1.0);
    const double corrected = 1.0 - std::pow(1.0 - 0.05, step);
    const double expect = 1.0 - std::pow(1.0 - corrected, static_cast<double>(range.count()));
    const float a = f.pixels[(4 * 9 + 4) * 4 + 3];
    EXPECT_NEAR(a, expect, 2e-5) << "step " << step;
    // And the continuous law exp(−τL) over the slab's length L = 20 (τ per unit length).
    const double tau = -std::log(1.0 - 0.05);
    EXPECT_NEAR(a, 1.0 - std::exp(-tau * 20.0), 0.05 * step + 1e-3);
  }
}

TEST(RayCaster, SphereSilhouette) {
  const int n = 32;
  const auto v = MakeVolume({n, n, n}, VoxelType::kU8, [&](int64_t i, int64_t j, int64_t k, int) {
    const double x = double(i) + 0.5 - n / 2.0, y = double(j) + 0.5 - n / 2.0,
                 z = double(k) + 0.5 - n / 2.0;
    return std::sqrt(x * x + y * y + z * z) < 10.0 ? 200.0 : 0.0;
  });
  const DenseSource src(v);
  auto tf = TransferFunction(
      {{0, 1, 1, 1, 0}, {99, 1, 1, 1, 0}, {100, 1, 1, 1, 1}, {255, 1, 1, 1, 1}}, {});
  const Frame f = Render(src, Request(64, 64, tf));
  // Half-extent R/zoom = |n|/2 = 27.7 spans 64 pixels: sphere radius 10 → ~11.5 pixels.
  const double px_per_unit = 64.0 / (2.0 * std::sqrt(3.0) * n / 2.0);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const double r = std::hypot(x + 0.5 - 32, y + 0.5 - 32) / px_per_unit;
      const float g = f.pixels[(y * 64 + x) * 3 + 1];
      if (r < 8.5) {
        EXPECT_GT(g, 0.95f) << x << "," << y;
      }
      if (r > 11.5) {
        EXPECT_EQ(g, 0.0f) << x << "," << y;
      }
    }
}

// An unoriented volume's index axes are R, A, S. Azimuth 0, elevation 0 is the anterior view:
// it looks along −y with +x (the patient's right) on the image's left and +z up; elevation 90
// at azimuth 0 looks down −z with +x on the left and −y up (docs/design.md §3).
TEST(RayCaster, OrientationConventions) {
  const int n = 24;
  auto marker = [&](int axis) {
    return MakeVolume({n, n, n}, VoxelType::kU8, [&](int64_t i, int64_t j, int64_t k, int) {
      const int64_t c[3] = {i, j, k};
      bool near_center = true;
      for (int a = 0; a < 3; ++a)
        if (a != axis && std::abs(double(c[a]) - n / 2.0) > 3) near_center = false;
      return near_center && c[axis] >= n - 5 ? 255.0 : 0.0;
    });
  };
  auto tf = TransferFunction(
      {{0, 1, 1, 1, 0}, {127, 1, 1, 1, 0}, {128, 1, 1, 1, 1}, {255, 1, 1, 1, 1}}, {});
  auto centroid = [&](const Frame& f) {
    double sx = 0, sy = 0, w = 0;
    for (int y = 0; y < f.height; ++y)
      for (int x = 0; x < f.width; ++x) {
        const float g = f.pixels[(y * f.width + x) * 3];
        sx += g * (x + 0.5);
        sy += g * (y + 0.5);
        w += g;
      }
    EXPECT_GT(w, 0);
    return std::pair<double, double>{sx / w - f.width / 2.0, sy / w - f.height / 2.0};
  };
  auto req = Request(48, 48, tf);
  {
    const DenseSource src(marker(0));  // +x marker, anterior view: left of centre
    auto [cx, cy] = centroid(Render(src, req));
    EXPECT_LT(cx, -5);
    EXPECT_NEAR(cy, 0, 1.5);
  }
  {
    const DenseSource src(marker(2));  // +z marker, front view: above centre (rows grow down)
    auto [cx, cy] = centroid(Render(src, req));
    EXPECT_NEAR(cx, 0, 1.5);
    EXPECT_LT(cy, -5);
  }
  {
    const DenseSource src(marker(1));  // +y marker seen from above at azimuth 0: below centre
    req.camera.elevation_deg = 90;
    auto [cx, cy] = centroid(Render(src, req));
    EXPECT_NEAR(cx, 0, 1.5);
    EXPECT_GT(cy, 5);
    req.camera.elevation_deg = 0;
    req.camera.azimuth_deg = 90;  // looking along +x: +y is to the left (r = d × z = (0,-1,0))
    const DenseSource src0(marker(1));
    auto [cx2, cy2] = centroid(Render(src0, req));
    EXPECT_LT(cx2, -5);
    EXPECT_NEAR(cy2, 0, 1.5);
  }
}

TEST(RayCaster, LosslessCompressedRenderEqualsUncompressed) {
  const auto v = Phantom({33, 40, 27}, VoxelType::kU8, 255);
  const auto file = Compress(v, 1.0);
  const CompressedSource cs(file->volume());
  const DenseSource ds(v);
  auto tf = TransferFunction({{0, 0, 0, 0, 0}, {60, 0.8, 0.6, 0.5, 0.05}, {200, 1, 1, 1, 0.6}}, {});
  tf.set_shading({true, 0.3, 0.7, 0.2, 20});
  auto req = Request(50, 40, tf);
  req.camera.azimuth_deg = 120;
  req.camera.elevation_deg = -30;
  const Frame a = Render(cs, req), b = Render(ds, req);
  EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * 4), 0);
  EXPECT_GT(a.counters.cells_decoded, 0u);
}

// A lossy volume renders the very pixels of its own decoded voxels held uncompressed, shaded
// or not: skipping is exact with the coded cell ranges too. Those
// are coarser than the exact ranges of the uncompressed copy, so the compressed source may
// take samples the copy skips (never the reverse), the two adding up to the same.
TEST(RayCaster, LossyCompressedRenderEqualsItsDecodedVolume) {
  const auto v = Phantom({45, 38, 41}, VoxelType::kU16, 4000);
  const auto file = Compress(v, 0.07);
  const CompressedSource cs(file->volume());
  const volume::Volume decoded = codec::DecodeToVolume(file->volume());
  ASSERT_NE(decoded.data, v.data) << "a lossless file: the test needs a lower target";
  const DenseSource ds(decoded);
  for (const bool shade : {false, true}) {
    auto tf = TransferFunction({{0, 0, 0, 0, 0},
                                {900, 0.8, 0.6, 0.5, 0},
                                {1500, 0.9, 0.7, 0.6, 0.2},
                                {4000, 1, 1, 1, 0.9}},
                               {});
    tf.set_shading({shade, 0.3, 0.7, 0.2, 20});
    auto req = Request(64, 48, tf);
    req.camera.azimuth_deg = 35;
    req.camera.elevation_deg = 20;
    const Frame a = Render(cs, req), b = Render(ds, req);
    EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * 4), 0)
        << "shade " << shade;
    EXPECT_GT(b.counters.samples_skipped, 0u) << "nothing skipped: the test needs another TF";
    EXPECT_GE(a.counters.samples, b.counters.samples);
    EXPECT_EQ(a.counters.samples + a.counters.samples_skipped,
              b.counters.samples + b.counters.samples_skipped);
  }
}

// Skipping stays exact where a cell's samples read the first voxels of the next cell: volumes of
// 0 and 65535 with the step on a cell boundary (constant, null cells on both sides), seen along
// each axis both ways and obliquely, shaded and not, from the compressed and the uncompressed
// source: with skipping, the pixels without it. (A range that
// left out the voxel after the cell would skip the samples that lean on the step.)
TEST(RayCaster, RgbVolumeTakesColourFromDataAndAlphaFromLuma) {
  const auto red = MakeVolume(
      {10, 12, 10}, VoxelType::kU8,
      [](int64_t, int64_t, int64_t, int c) { return c == 0 ? 200.0 : 0.0; }, 3);
  const DenseSource src(red);
  // Luma of (200, 0, 0) is 50: opaque there, transparent elsewhere.
  auto tf = TransferFunction(
      {{0, 0, 1, 0, 0}, {49, 0, 1, 0, 0}, {50, 0, 1, 0, 0.5}, {255, 0, 1, 0, 0.5}}, {});
  auto req = Request(9, 9, tf);
  req.alpha = true;
  const Frame f = Render(src, req);
  const float* centre = &f.pixels[(4 * 9 + 4) * 4];
  EXPECT_GT(centre[3], 0.9f);
  EXPECT_NEAR(centre[0], centre[3] * 200.0f / 255.0f, 1e-4f);  // the data's red, not the TF's green
  EXPECT_EQ(centre[1], 0.0f);
  EXPECT_EQ(centre[2], 0.0f);
  // Lossless compressed RGB renders the same bits as the uncompressed source.
  std::mt19937 rng(9);
  const auto noisy = MakeVolume(
      {21, 17, 19}, VoxelType::kU8,
      [&](int64_t, int64_t, int64_t, int) { return double(rng() % 256); }, 3);
  const auto file = Compress(noisy, 1.0);
  const CompressedSource cs(file->volume());
  const DenseSource ds(noisy);
  auto req2 = Request(
      30, 24, TransferFunction({{0, 1, 1, 1, 0}, {100, 1, 1, 1, 0.1}, {255, 1, 1, 1, 0.4}}, {}));
  req2.camera.azimuth_deg = 70;
  const Frame a = Render(cs, req2), b = Render(ds, req2);
  EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * 4), 0);
}

TEST(RayCaster, ExtremesRenderFinitePixels) {
  const auto one =
      MakeVolume({1, 1, 1}, VoxelType::kU16, [](int64_t, int64_t, int64_t, int) { return 7.0; });
  const auto head = Phantom({20, 24, 16}, VoxelType::kI16, 3000);
  const auto tf = Constant(-40000, 70000, 0.3);
  struct Case {
    const char* name;
    const volume::Volume* v;
    int w, h;
    double step, az, el, zoom, fov;
  };
  const Case cases[] = {
      {"one voxel", &one, 8, 8, 0.5, 10, 10, 1, 0},
      {"1x1 image", &head, 1, 1, 0.5, 0, 0, 1, 0},
      {"tiny step", &head, 6, 6, 0.001, 0, 0, 1, 0},
      {"huge step", &head, 16, 16, 64, 0, 0, 1, 0},
      {"straight down", &head, 16, 16, 0.5, 37, 90, 1, 0},
      {"straight up", &head, 16, 16, 0.5, 0, -90, 1, 0},
      {"axis parallel", &head, 16, 16, 0.5, 90, 0, 1, 0},
      {"inside, perspective", &head, 16, 16, 0.5, 10, 5, 8, 60},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const DenseSource ds(*c.v);
    auto req = Request(c.w, c.h, tf);
    req.step = c.step;
    req.camera = {c.az, c.el, c.zoom, c.fov};
    for (bool shade : {true, false}) {
      SCOPED_TRACE(shade ? "shaded" : "unshaded");
      req.tf.set_shading({shade, 0.3, 0.7, 0.2, 20});
      const Frame f = Render(ds, req);
      float sum = 0;
      for (float p : f.pixels) {
        ASSERT_TRUE(std::isfinite(p));
        sum += p;
      }
      // At step 64 (64 voxel spacings) no sample need land inside this small box.
      if (c.step < 64) {
        EXPECT_GT(sum, 0.0f) << "nothing visible";
      }
    }
  }
}

// A packet whose rays' sample indices would overflow its 32-bit lanes (2^31 samples along a
// ray: not a size a test can render) is traced ray by ray, with the one-ray march's bits. The
// span is lowered here so that some packets of an ordinary frame take that path and others not.
TEST(RayCaster, PacketsTooLongForTheirLanesAreTracedRayByRay) {
  const test::ObliqueView view;
  const VolumeSource& src = view.source;
  auto req = view.request;
  for (const bool shade : {false, true}) {
    SCOPED_TRACE(shade ? "shaded" : "unshaded");
    req.tf.set_shading({shade, 0.3, 0.7, 0.2, 20});
    Frame rays;
    {
      ScopedOneRayMarchForTesting one_ray;
      rays = Render(src, req, 16, 1);
    }
    const Frame packets = Render(src, req, 16, 1);
    EXPECT_EQ(packets.counters.packets_traced_as_rays, 0u);
    Frame split;
    {
      // Rays of ~30 voxels at step 0.5: some packets span more.
      ScopedPacketIndexSpanForTesting span(60);
      split = Render(src, req, 16, 1);
    }
    EXPECT_GT(split.counters.packets_traced_as_rays, 0u);
    EXPECT_LT(split.counters.packets_traced_as_rays, static_cast<uint64_t>(48 * 40 / 4));
    for (const Frame* f :
         {static_cast<const Frame*>(&packets), static_cast<const Frame*>(&split)}) {
      EXPECT_EQ(std::memcmp(f->pixels.data(), rays.pixels.data(), rays.pixels.size() * 4), 0);
      EXPECT_EQ(f->counters.samples, rays.counters.samples);
      EXPECT_EQ(f->counters.samples_skipped, rays.counters.samples_skipped);
      EXPECT_EQ(f->counters.rays_terminated, rays.counters.rays_terminated);
    }
  }
}

// A thread's bricks live with its decoded cells: the next frame of the same source (another
// camera, as a worker's next job) assembles only the bricks the first did not, and the pixels
// are a fresh renderer's.

}  // namespace
}  // namespace zc::render
