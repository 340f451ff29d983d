#include "common/render/packet_kernel.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <string>

#include "tests/render/render_test_util.h"
#include "tests/support/test_volumes.h"

namespace zc::render {
namespace {

using test::Compress;
using test::Render;
using test::Request;
using test::SamePixels;
using volume::VoxelType;

// The kernel is compiled for several instruction sets and runs the one the tests ask for: each
// gives its own lane count (4 in 128-bit vectors, 8 in AVX2's, 16 in AVX-512's), and without a
// test's choice the CPU's best.
TEST(PacketKernel, RunsTheInstructionSetTestsAskFor) {
  const auto targets = PacketKernelTargets();
  ASSERT_FALSE(targets.empty());
  std::set<int> widths;
  for (const int64_t target : targets) {
    ScopedPacketTargetForTesting use(target);
    const PacketKernel k = ChoosePacketKernel(1, false);
    EXPECT_EQ(std::string(k.target), PacketKernelTargetName(target));
    EXPECT_EQ(k.lanes, k.pixels_wide * k.pixels_high);
    EXPECT_TRUE(k.lanes == 4 || k.lanes == 8 || k.lanes == 16) << k.lanes;
    widths.insert(k.lanes);
    std::printf("[   NOTE   ] %s: %d lanes, packets of %dx%d pixels\n", k.target, k.lanes,
                k.pixels_wide, k.pixels_high);
  }
  // Highway lists the best target first.
  EXPECT_EQ(std::string(ChoosePacketKernel(1, true).target), PacketKernelTargetName(targets[0]));
  EXPECT_GE(targets.size(), 2u) << "EMU128 and at least one native instruction set";
  if (widths.size() < 2)
    std::printf("[   NOTE   ] this CPU runs only %d-lane packets\n", *widths.begin());
}

// Every instruction set the CPU runs gives the one-ray march's bits and counters for every kind
// of frame the renderer makes: shaded and unshaded, orthographic and perspective (the eye
// inside the volume too), scalar and RGB, compressed and uncompressed, with partial packets,
// without early termination, tiny and huge steps, straight down and along an axis, and a
// volume stored obliquely.
TEST(PacketKernel, EveryTargetGivesTheOneRayMarchsBits) {
  const auto v = zc::test::Phantom({37, 30, 26}, VoxelType::kU16, 4000);
  const auto file = Compress(v, 0.07);
  const CompressedSource compressed(file->volume());
  const DenseSource dense(v);
  // The same voxels stored obliquely: rotated 25° about z and 15° about x, anisotropic, off
  // the origin (rays reach voxel space through the general affine, normals through A⁻ᵀ).
  auto tilted = v;
  {
    const double cz = std::cos(0.436), sz = std::sin(0.436), cx = std::cos(0.262),
                 sx = std::sin(0.262), s[3] = {0.9, 1.2, 0.7};
    const double r[3][3] = {{cz, -sz, 0}, {cx * sz, cx * cz, -sx}, {sx * sz, sx * cz, cx}};
    volume::Affine m{};
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) m[i * 4 + j] = r[i][j] * s[j];
      m[i * 4 + 3] = 7.0 * (i + 1) - 12.0;
    }
    m[15] = 1;
    volume::SetOrientation(tilted, m, volume::OrientationSource::kFlag);
  }
  const auto tilted_file = Compress(tilted, 0.07);
  const CompressedSource tilted_compressed(tilted_file->volume());
  const DenseSource tilted_dense(tilted);
  std::mt19937 rng(3);
  const auto rgb = zc::test::MakeVolume(
      {21, 17, 19}, VoxelType::kU8,
      [&](int64_t i, int64_t j, int64_t k, int c) {
        const double x = double(i) - 10, y = double(j) - 8, z = double(k) - 9;
        const double blob = 255.0 * std::exp(-(x * x + y * y + z * z) / 40.0);
        return std::min(255.0, blob * (c + 1) / 3.0 + double(rng() % 30));
      },
      3);
  const DenseSource rgb_dense(rgb);
  const auto rgb_file = Compress(rgb, 1.0);
  const CompressedSource rgb_compressed(rgb_file->volume());
  const auto one = zc::test::MakeVolume({1, 1, 1}, VoxelType::kU16,
                                        [](int64_t, int64_t, int64_t, int) { return 7.0; });
  const DenseSource one_src(one);
  const auto scalar_tf = TransferFunction(
      {{0, 0, 0, 0, 0}, {1500, 1, 0.5, 0.2, 0}, {2600, 1, 0.9, 0.8, 0.3}, {4000, 1, 1, 1, 0.9}},
      {});
  const auto rgb_tf = TransferFunction(
      {{0, 1, 1, 1, 0}, {40, 1, 1, 1, 0}, {100, 1, 1, 1, 0.2}, {255, 1, 1, 1, 0.6}}, {});
  struct Case {
    const char* name;
    const VolumeSource* src;
    int w, h, tile;
    double step, az, el, zoom, fov, ert;
    bool alpha;
  };
  const Case cases[] = {
      {"default, compressed", &compressed, 61, 47, 16, 0.5, 33, 21, 1, 0, 0.99, false},
      {"default, uncompressed", &dense, 61, 47, 16, 0.5, 33, 21, 1, 0, 0.99, false},
      {"partial packets", &compressed, 23, 19, 7, 0.5, 200, -15, 1.3, 0, 0.99, false},
      {"no early termination", &compressed, 40, 40, 16, 0.5, 10, 5, 1, 0, 1.0, true},
      {"straight down", &dense, 32, 32, 8, 0.5, 37, 90, 1, 0, 0.99, false},
      {"axis parallel", &compressed, 32, 32, 16, 1, 90, 0, 1, 0, 0.99, false},
      {"tiny step", &compressed, 9, 9, 4, 0.01, 0, 0, 1, 0, 0.99, false},
      {"huge step", &compressed, 33, 17, 16, 7, 45, 45, 1, 0, 0.99, false},
      {"perspective inside", &compressed, 30, 22, 16, 0.5, 10, 5, 8, 60, 0.99, true},
      {"perspective outside", &dense, 27, 27, 16, 0.3, 250, -60, 1.5, 40, 0.9, false},
      {"one voxel", &one_src, 13, 11, 16, 0.5, 10, 10, 1, 0, 0.99, false},
      {"rgb, uncompressed", &rgb_dense, 30, 24, 16, 0.5, 70, 20, 1, 0, 0.99, false},
      {"rgb, compressed, perspective", &rgb_compressed, 26, 26, 8, 0.4, 300, -20, 1.2, 45, 0.99,
       true},
      {"oblique, compressed", &tilted_compressed, 41, 35, 16, 0.5, 140, 25, 1.1, 0, 0.99, false},
      {"oblique, uncompressed, perspective", &tilted_dense, 36, 30, 16, 0.6, 260, -30, 1.4, 40,
       0.99, true},
  };
  const auto targets = PacketKernelTargets();
  int compared = 0;
  for (const auto& c : cases)
    for (const bool shade : {false, true}) {
      SCOPED_TRACE(std::string(c.name) + (shade ? ", shaded" : ", unshaded"));
      auto req = Request(c.w, c.h,
                         c.src == &one_src ? test::Constant(0, 10, 0.3)
                         : c.src == &rgb_dense || c.src == &rgb_compressed ? rgb_tf
                                                                           : scalar_tf);
      req.tf.set_shading({shade, 0.3, 0.7, 0.2, 20});
      req.step = c.step;
      req.camera = {c.az, c.el, c.zoom, c.fov};
      req.ert = c.ert;
      req.alpha = c.alpha;
      Frame rays;
      {
        ScopedOneRayMarchForTesting one_ray;
        rays = Render(*c.src, req, c.tile, 1);
      }
      ASSERT_GT(rays.counters.samples, 0u);
      for (const int64_t target : targets) {
        SCOPED_TRACE(PacketKernelTargetName(target));
        ScopedPacketTargetForTesting use(target);
        const Frame packets = Render(*c.src, req, c.tile, 2);
        EXPECT_TRUE(SamePixels(packets, rays));
        EXPECT_EQ(packets.counters.samples, rays.counters.samples);
        EXPECT_EQ(packets.counters.samples_skipped, rays.counters.samples_skipped);
        EXPECT_EQ(packets.counters.rays_terminated, rays.counters.rays_terminated);
        EXPECT_EQ(packets.counters.packets_traced_as_rays, 0u);
        ++compared;
      }
    }
  EXPECT_EQ(compared, static_cast<int>(std::size(cases) * 2 * targets.size()));
}

// The benchmarks' count of cells holding a visible sample is the same from packets.
TEST(PacketKernel, PacketsTrackTheOneRayMarchsVisibleCells) {
  const test::ObliqueView view;
  const VolumeSource& src = view.source;
  auto req = view.request;
  req.track_visible_cells = true;
  for (const bool shade : {false, true}) {
    req.tf.set_shading({shade, 0.3, 0.7, 0.2, 20});
    Frame rays;
    {
      ScopedOneRayMarchForTesting one_ray;
      rays = Render(src, req, 16, 1);
    }
    const Frame packets = Render(src, req, 16, 2);
    EXPECT_GT(rays.cells_with_visible_samples, 10u);
    EXPECT_EQ(packets.cells_with_visible_samples, rays.cells_with_visible_samples);
    EXPECT_TRUE(SamePixels(packets, rays));
  }
}

}  // namespace
}  // namespace zc::render
