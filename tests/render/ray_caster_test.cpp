#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#include "common/codec/decode.h"
#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/render/frame_renderer.h"
#include "common/render/ray_caster.h"
#include "common/util/check.h"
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

TEST(RayCaster, TileSizeAndThreadsDoNotChangeAPixel) {
  const auto v = Phantom({40, 36, 30}, VoxelType::kU16, 4000);
  const auto file = Compress(v, 0.07);
  const CompressedSource src(file->volume());
  auto tf = TransferFunction(
      {{0, 0, 0, 0, 0}, {1500, 1, 0.5, 0.2, 0}, {2600, 1, 0.9, 0.8, 0.3}, {4000, 1, 1, 1, 0.9}},
      {});
  tf.set_shading({true, 0.3, 0.7, 0.2, 20});
  auto req = Request(61, 47, tf);
  req.camera.azimuth_deg = 33;
  req.camera.elevation_deg = 21;
  const Frame a = Render(src, req, 16, 2);
  const Frame b = Render(src, req, 7, 1);
  const Frame c = Render(src, req, 64, 2);
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * 4), 0);
  EXPECT_EQ(std::memcmp(a.pixels.data(), c.pixels.data(), a.pixels.size() * 4), 0);
  // Skipping and early termination are optimizations: without skipping, the same pixels.
  req.skipping = false;
  const Frame d = Render(src, req, 16, 2);
  EXPECT_EQ(std::memcmp(a.pixels.data(), d.pixels.data(), a.pixels.size() * 4), 0);
  EXPECT_GT(a.counters.samples_skipped, 0u);
  EXPECT_EQ(d.counters.samples_skipped, 0u);
  EXPECT_LT(a.counters.samples, d.counters.samples);
}

// The frame's counters are the sum over all tiles whichever threads ran them: on a loaded
// machine one thread may run both of the frame's thread bodies, one after the other (the
// counters of the first were once replaced by the second's, and came out as 0). Busy threads
// make that likely; the counters must not change in any of the repeats.
TEST(RayCaster, FrameCountersDoNotDependOnHowThreadsRanTheBodies) {
  const auto v = Phantom({24, 20, 18}, VoxelType::kU16, 4000);
  const auto file = Compress(v, 0.07);
  const CompressedSource src(file->volume());
  auto req = Request(24, 24, TransferFunction({{0, 0, 0, 0, 0}, {4000, 1, 1, 1, 0.5}}, {}));
  const Frame reference = Render(src, req, 4, 1);
  ASSERT_GT(reference.counters.samples, 0u);
  std::atomic<bool> stop{false};
  std::vector<std::thread> hogs;
  for (int i = 0; i < 4; ++i)
    hogs.emplace_back([&stop] {
      volatile uint64_t x = 0;
      while (!stop.load(std::memory_order_relaxed)) x = x + 1;
    });
  int wrong = 0;
  for (int r = 0; r < 300; ++r) {
    const Frame f = Render(src, req, 4, 2);
    wrong += f.counters.samples != reference.counters.samples ||
             f.counters.samples_skipped != reference.counters.samples_skipped;
  }
  stop = true;
  for (auto& t : hogs) t.join();
  EXPECT_EQ(wrong, 0) << "of 300 frames rendered on 2 threads beside 4 busy ones";
}

// The frame's tile pool: every tile exactly once, whatever order the threads ask in; two
// threads take one band from its two ends (each a contiguous run: their caches meet along one
// line), four take two bands in pairs until one runs out.
TEST(RayCaster, TileQueueHandsOutEveryTileOnceInBandsFromBothEnds) {
  std::mt19937 rng(11);
  for (int threads = 1; threads <= 5; ++threads)
    for (const int64_t tiles : {0, 1, 2, 7, 100})
      for (int order = 0; order < 20; ++order) {
        TileQueue queue(tiles, threads);
        std::vector<std::vector<int64_t>> got(static_cast<size_t>(threads));
        std::vector<int> live(static_cast<size_t>(threads));
        for (int t = 0; t < threads; ++t) live[t] = t;
        std::vector<int> seen(static_cast<size_t>(tiles), 0);
        while (!live.empty()) {
          const size_t pick = rng() % live.size();
          const int64_t tile = queue.Next(live[pick]);
          if (tile < 0) {
            live.erase(live.begin() + static_cast<std::ptrdiff_t>(pick));
            continue;
          }
          ASSERT_LT(tile, tiles);
          ++seen[static_cast<size_t>(tile)];
          got[static_cast<size_t>(live[pick])].push_back(tile);
        }
        for (int64_t t = 0; t < tiles; ++t) EXPECT_EQ(seen[t], 1) << "tile " << t;
        if (threads == 2 && tiles > 0) {
          // Thread 0 counts up from 0, thread 1 down from the last: a prefix and the rest.
          for (size_t i = 0; i < got[0].size(); ++i) EXPECT_EQ(got[0][i], static_cast<int64_t>(i));
          for (size_t i = 0; i < got[1].size(); ++i)
            EXPECT_EQ(got[1][i], tiles - 1 - static_cast<int64_t>(i));
        }
      }
  TileQueue four(100, 4);
  EXPECT_EQ(four.Next(0), 0);
  EXPECT_EQ(four.Next(1), 49);
  EXPECT_EQ(four.Next(2), 50);
  EXPECT_EQ(four.Next(3), 99);
  for (int i = 0; i < 48; ++i) four.Next(0);  // band 0 is done: 0..48 and 49 handed out
  EXPECT_EQ(four.Next(1), 98);                // thread 1 helps band 1, from its far end
  EXPECT_EQ(four.Next(2), 51);
}

// A worker's successive jobs share the visibility when only the camera or the colours change,
// and the frames are those of fresh scenes; a different opacity, step or source is not shared.
TEST(RayCaster, VisibilityIsReusedOnlyWhenItStillHolds) {
  const auto v = Phantom({40, 36, 30}, VoxelType::kU16, 4000);
  const auto file = Compress(v, 0.07);
  const CompressedSource src(file->volume());
  auto tf = TransferFunction({{0, 0, 0, 0, 0}, {1500, 1, 0.5, 0.2, 0}, {4000, 1, 1, 1, 0.9}}, {});
  const auto first = Request(48, 40, tf);
  const Scene s1(src, first);

  auto turned = first;  // another camera and other colours, same opacity
  turned.camera.azimuth_deg = 70;
  turned.tf = TransferFunction({{0, 0, 0, 0, 0}, {1500, 0, 1, 0, 0}, {4000, 0, 0, 1, 0.9}}, {});
  const Scene reused(src, turned, s1.visibility());
  EXPECT_EQ(reused.visibility(), s1.visibility());
  FrameOptions o;
  o.tile_width = o.tile_height = 16;
  const Frame a = RenderFrame(reused, o), b = Render(src, turned);
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * 4), 0);
  EXPECT_GT(a.counters.samples_skipped, 0u);

  auto opaque_sooner = first;  // α > 0 from a lower value: more regions visible
  opaque_sooner.tf =
      TransferFunction({{0, 0, 0, 0, 0}, {500, 1, 1, 1, 0.2}, {4000, 1, 1, 1, 0.9}}, {});
  EXPECT_NE(Scene(src, opaque_sooner, s1.visibility()).visibility(), s1.visibility());
  auto no_skip = first;
  no_skip.skipping = false;
  EXPECT_NE(Scene(src, no_skip, s1.visibility()).visibility(), s1.visibility());
  const auto other_file = Compress(v, 0.07);
  const CompressedSource other(other_file->volume());
  EXPECT_NE(Scene(other, first, s1.visibility()).visibility(), s1.visibility());
}

// The tiles a farm master fills itself: exactly those whose pixels are all the background,
// here with a perspective camera and a zoomed-out orthographic one.
TEST(RayCaster, BackgroundTilesAreExactlyTheTilesThatMissTheVolume) {
  const auto v = Phantom({30, 24, 40}, VoxelType::kU8, 255);
  const DenseSource src(v);
  auto tf =
      TransferFunction({{0, 0.5, 0.5, 0.5, 0.02}, {255, 1, 1, 1, 0.02}}, {});  // α > 0 all over
  for (const double fov : {0.0, 50.0}) {
    auto req = Request(64, 48, tf);
    req.camera = {30, 15, fov > 0 ? 1.0 : 0.6, fov};
    req.background = {0.25f, 0.5f, 0.75f};
    const auto tiles = SplitIntoTiles(req.width, req.height, 8, 8);
    const Scene scene(src, req);
    const auto background = BackgroundTiles(scene.camera(), scene.delta(), tiles);
    const Frame f = Render(src, req, 8, 1);
    int flagged = 0, unflagged_all_background = 0;
    for (size_t i = 0; i < tiles.size(); ++i) {
      bool all_background = true;
      for (int y = tiles[i].y0; y < tiles[i].y1; ++y)
        for (int x = tiles[i].x0; x < tiles[i].x1; ++x)
          for (int c = 0; c < 3; ++c)
            all_background &= f.pixels[(static_cast<size_t>(y) * req.width + x) * 3 + c] ==
                              req.background[static_cast<size_t>(c)];
      if (background[i]) {
        ++flagged;
        EXPECT_TRUE(all_background) << "tile " << i << " fov " << fov;
      } else {
        unflagged_all_background += all_background;
      }
    }
    EXPECT_GT(flagged, 0) << fov;
    EXPECT_LT(flagged, static_cast<int>(tiles.size())) << fov;
    // Every ray that enters takes a sample with α > 0 here, so no other tile is all background.
    EXPECT_EQ(unflagged_all_background, 0) << fov;
  }
}

// BackgroundTiles skips the per-pixel test for tiles far outside the box's projected image;
// over random cameras (orthographic and perspective, straight up and down, the eye inside the
// volume, 1-voxel and flat volumes, anisotropic spacing) and tile grids it flags exactly the
// tiles the per-pixel test flags.
TEST(RayCaster, BackgroundTilesEqualThePerPixelTestForRandomCameras) {
  std::mt19937 rng(20261213);
  const auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  const auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  int flagged = 0, total = 0;
  for (int round = 0; round < 400; ++round) {
    const std::array<int64_t, 3> dims{pick(1, 40), pick(1, 40), pick(1, 40)};
    const std::array<double, 3> spacing{uniform(0.3, 3), uniform(0.3, 3), uniform(0.3, 3)};
    const double fovs[] = {0, 0, 20, 60, 120, 170};
    const double elevations[] = {-90, 90, uniform(-90, 90), uniform(-90, 90)};
    const CameraParams params{uniform(0, 360), elevations[pick(0, 3)], uniform(0.2, 6),
                              fovs[pick(0, 5)]};
    const int width = pick(1, 48), height = pick(1, 48);
    const Camera camera(params, WorldFrame(dims, volume::IndexAffine(spacing)), width, height);
    const double delta = uniform(0.05, 4);
    const auto tiles = SplitIntoTiles(width, height, pick(1, 16), pick(1, 16));
    const auto fast = BackgroundTiles(camera, delta, tiles);
    const auto reference = BackgroundTilesPerPixel(camera, delta, tiles);
    for (size_t i = 0; i < tiles.size(); ++i) {
      ASSERT_EQ(fast[i], reference[i]) << "round " << round << " tile " << i;
      flagged += fast[i];
      ++total;
    }
  }
  EXPECT_GT(flagged, total / 10);  // the views do leave plenty of background
  EXPECT_LT(flagged, total);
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
TEST(RayCaster, SkippingIsExactAtStepsOnCellBoundaries) {
  const std::pair<double, double> views[] = {{0, 0},  {180, 0}, {90, 0},  {270, 0},
                                             {0, 90}, {0, -90}, {35, 20}, {200, -30}};
  for (int axis = 0; axis < 3; ++axis)
    for (const bool high_first : {false, true}) {
      const auto v =
          MakeVolume({24, 20, 28}, VoxelType::kU16, [&](int64_t i, int64_t j, int64_t k, int) {
            const int64_t p[3] = {i, j, k};
            return (p[axis] >= 12) != high_first ? 65535.0 : 0.0;
          });
      const auto file = Compress(v, 0.07);
      const CompressedSource cs(file->volume());
      const DenseSource ds(v);
      for (const VolumeSource* src :
           {static_cast<const VolumeSource*>(&cs), static_cast<const VolumeSource*>(&ds)})
        for (const bool shade : {false, true}) {
          uint64_t skipped = 0;
          for (const auto& [az, el] : views) {
            auto tf = TransferFunction(
                {{0, 0, 0, 0, 0}, {40000, 1, 0.8, 0.6, 0}, {65535, 1, 1, 1, 0.4}}, {});
            tf.set_shading({shade, 0.3, 0.7, 0.2, 20});
            auto req = Request(32, 30, tf);
            req.camera.azimuth_deg = az;
            req.camera.elevation_deg = el;
            const Frame a = Render(*src, req);
            req.skipping = false;
            const Frame b = Render(*src, req);
            EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * 4), 0)
                << "axis " << axis << (high_first ? " high first" : " low first") << ", "
                << (src == &cs ? "compressed" : "uncompressed") << ", shade " << shade << ", view "
                << az << "/" << el;
            skipped += a.counters.samples_skipped;
          }
          EXPECT_GT(skipped, 0u);
        }
    }
}

// Every cell's range holds every value its samples read (the exact ranges of the decoded
// voxels) and is never wider than the coded one. In a lossy file null cells are their smooth
// prediction (the coded range bounds them); in a lossless one a null cell is constant, and its
// range, the hull of its value and what its rim reads, is narrower for many cells.
TEST(RayCaster, CellRangesHoldWhatTheirSamplesRead) {
  const auto phantom = Phantom({45, 38, 41}, VoxelType::kU16, 4000);
  const auto blocks =
      MakeVolume({45, 38, 41}, VoxelType::kU16, [](int64_t i, int64_t j, int64_t k, int) {
        return 20.0 + 1490.0 * double((i / 12 + j / 12 + k / 12) % 3);
      });
  for (const auto& [v, target] : {std::pair{&phantom, 0.07}, std::pair{&blocks, 1.0}}) {
    SCOPED_TRACE(target);
    const auto file = Compress(*v, target);
    const codec::CompressedVolume& cv = file->volume();
    const CompressedSource cs(cv);
    const DenseSource exact(codec::DecodeToVolume(cv));
    const double scale = cv.info().SampleScale(), offset = cv.info().SampleOffset();
    int null_cells = 0, narrower = 0;
    for (int64_t b = 0; b < cv.block_count(); ++b)
      for (int c = 0; c < codec::kCellsPerBlock; ++c) {
        const auto bc = cv.block_counts();
        const auto cc = codec::CellCoords(c);
        if ((b % bc[0] * 4 + cc[0]) * 4 >= v->dims[0] ||
            (b / bc[0] % bc[1] * 4 + cc[1]) * 4 >= v->dims[1] ||
            (b / bc[0] / bc[1] * 4 + cc[2]) * 4 >= v->dims[2])
          continue;  // a padding-only cell: never sampled
        const ValueRange r = cs.CellRange(b, c), e = exact.CellRange(b, c);
        ASSERT_LE(r.min, e.min) << "block " << b << " cell " << c;
        ASSERT_GE(r.max, e.max) << "block " << b << " cell " << c;
        const codec::SampleRange coded = cv.CellRange(b, c);
        const double lo = std::min(coded.min * scale + offset, coded.max * scale + offset),
                     hi = std::max(coded.min * scale + offset, coded.max * scale + offset);
        EXPECT_GE(r.min, lo);
        EXPECT_LE(r.max, hi);
        null_cells += cv.CellIsNull(b, c);
        narrower += r.min > lo || r.max < hi;
      }
    EXPECT_GT(null_cells, 100);
    if (cv.predicted())
      EXPECT_EQ(narrower, 0);
    else
      EXPECT_GT(narrower, null_cells / 10);
  }
}

// The uncompressed source's cells hold the volume's voxels (clamped past its far faces) and
// their ranges are exact over the voxels their samples read, x0..x0 + 4 clamped per axis,
// checked voxel by voxel against the volume for every stored type, RGB, rescaled data, odd
// and 1-voxel grids.
TEST(RayCaster, UncompressedCellsAndRangesAreTheVolumes) {
  std::mt19937 rng(7);
  struct Case {
    std::array<int64_t, 3> dims;
    VoxelType type;
    int channels;
  };
  for (const Case& k :
       {Case{{37, 21, 50}, VoxelType::kU8, 1}, Case{{16, 16, 16}, VoxelType::kU16, 1},
        Case{{1, 1, 1}, VoxelType::kI16, 1}, Case{{33, 17, 5}, VoxelType::kF32, 1},
        Case{{19, 40, 23}, VoxelType::kU8, 3}, Case{{64, 3, 70}, VoxelType::kI16, 1}}) {
    auto v = MakeVolume(
        k.dims, k.type,
        [&](int64_t, int64_t, int64_t, int) {
          return static_cast<double>(std::uniform_int_distribution<int>(0, 250)(rng));
        },
        k.channels);
    if (k.channels == 1) {
      v.rescale_slope = 0.75;
      v.rescale_intercept = -3.5;
    }
    const DenseSource src(v);
    const int vpv = src.values_per_voxel();
    const auto& d = v.dims;
    const auto value = [&](int64_t i, int64_t j, int64_t l, int ch) {
      const int64_t idx =
          v.Index(std::min(i, d[0] - 1), std::min(j, d[1] - 1), std::min(l, d[2] - 1));
      if (vpv == 1) return static_cast<double>(static_cast<float>(v.DataValue(idx)));
      if (ch < 3) return v.StoredValue(idx, ch);
      return (v.StoredValue(idx, 0) + 2 * v.StoredValue(idx, 1) + v.StoredValue(idx, 2)) * 0.25;
    };
    const auto bc = src.block_counts();
    uint64_t histogram = 0;
    for (uint64_t n : src.histogram()) histogram += n;
    EXPECT_EQ(histogram, static_cast<uint64_t>(v.VoxelCount()));
    for (int64_t b = 0; b < bc[0] * bc[1] * bc[2]; ++b) {
      ValueRange blk{INFINITY, -INFINITY};
      for (int c = 0; c < 64; ++c) {
        const auto cc = codec::CellCoords(c);
        const int64_t x0 = (b % bc[0] * 4 + cc[0]) * 4, y0 = (b / bc[0] % bc[1] * 4 + cc[1]) * 4,
                      z0 = (b / bc[0] / bc[1] * 4 + cc[2]) * 4;
        for (int q = 0; q < 64; ++q)
          for (int ch = 0; ch < vpv; ++ch)
            ASSERT_EQ(src.CellValues(b, c)[q * vpv + ch],
                      static_cast<float>(value(x0 + (q & 3), y0 + (q >> 2 & 3), z0 + (q >> 4), ch)))
                << "block " << b << " cell " << c << " voxel " << q;
        const ValueRange r = src.CellRange(b, c);
        blk.min = std::min(blk.min, r.min);
        blk.max = std::max(blk.max, r.max);
        if (x0 >= d[0] || y0 >= d[1] || z0 >= d[2]) continue;  // padding only: never sampled
        ValueRange e{INFINITY, -INFINITY};
        for (int64_t l = z0; l <= std::min(z0 + 4, d[2] - 1); ++l)
          for (int64_t j = y0; j <= std::min(y0 + 4, d[1] - 1); ++j)
            for (int64_t i = x0; i <= std::min(x0 + 4, d[0] - 1); ++i) {
              e.min = std::min(e.min, value(i, j, l, vpv - 1));
              e.max = std::max(e.max, value(i, j, l, vpv - 1));
            }
        ASSERT_EQ(r.min, e.min) << "block " << b << " cell " << c;
        ASSERT_EQ(r.max, e.max) << "block " << b << " cell " << c;
      }
      EXPECT_EQ(src.BlockRange(b).min, blk.min);
      EXPECT_EQ(src.BlockRange(b).max, blk.max);
    }
  }
}

// Visibility answers, for every block, supercell and cell, whether the table makes its range
// (widened by its float slack) visible, a region only where the one holding it is: the answers
// of asking each region in turn, whatever shortcuts it takes (regions inside an all-visible
// one, a null cell's coded range before its rim's).
TEST(RayCaster, VisibilityIsEachRegionsRangeAgainstTheTable) {
  const auto v = Phantom({45, 38, 41}, VoxelType::kU16, 4000);
  const auto file = Compress(v, 0.07);
  const CompressedSource compressed(file->volume());
  const DenseSource dense(v);
  int all_visible_blocks = 0, skipped_cells = 0;
  for (const VolumeSource* src :
       {static_cast<const VolumeSource*>(&compressed), static_cast<const VolumeSource*>(&dense)}) {
    const double hi = src->value_range().max;
    for (const TransferFunction& tf : {Constant(0, hi, 0.5), Constant(0, hi, 0.0),
                                       TransferFunction({{0, 1, 1, 1, 0},
                                                         {0.3 * hi, 1, 1, 1, 0},
                                                         {0.5 * hi, 1, 1, 1, 0.4},
                                                         {hi, 1, 1, 1, 0.4}},
                                                        {}),
                                       TransferFunction({{0, 1, 1, 1, 0},
                                                         {0.2 * hi, 1, 1, 1, 0},
                                                         {0.3 * hi, 1, 1, 1, 0.7},
                                                         {0.4 * hi, 1, 1, 1, 0},
                                                         {hi, 1, 1, 1, 0}},
                                                        {})}) {
      const BakedTransferFunction table(tf, src->value_range().min, hi, 1.0);
      const Visibility vis(*src, table, true);
      const auto visible = [&](ValueRange r) {
        const double eps = (std::abs(r.min) + std::abs(r.max) + 1.0) * 1e-6;
        return table.AnyVisible(r.min - eps, r.max + eps);
      };
      const auto bc = src->block_counts();
      for (int64_t b = 0; b < bc[0] * bc[1] * bc[2]; ++b) {
        const bool bv = visible(src->BlockRange(b));
        ASSERT_EQ(vis.BlockVisible(b), bv) << "block " << b;
        all_visible_blocks +=
            bv && table.AllVisible(src->BlockRange(b).min, src->BlockRange(b).max);
        for (int c = 0; c < 64; ++c) {
          const bool sv = bv && visible(src->SupercellRange(b, c / 8));
          const bool cv = sv && visible(src->CellRange(b, c));
          ASSERT_EQ(vis.SupercellVisible(b, c / 8), sv) << "block " << b << " cell " << c;
          ASSERT_EQ(vis.CellVisible(b, c), cv) << "block " << b << " cell " << c;
          const auto cc = codec::CellCoords(c);
          const int64_t key =
              b % bc[0] * 4 + cc[0] +
              bc[0] * 4 *
                  (b / bc[0] % bc[1] * 4 + cc[1] + bc[1] * 4 * (b / bc[0] / bc[1] * 4 + cc[2]));
          ASSERT_EQ(vis.InvisibleShift(key), !bv ? 4 : !sv ? 3 : !cv ? 2 : 0);
          skipped_cells += !cv;
        }
      }
    }
  }
  EXPECT_GT(all_visible_blocks, 10);  // the shortcut is taken
  EXPECT_GT(skipped_cells, 1000);     // and so is skipping
}

// RGB volumes: colour from the data, opacity from the TF applied to the luma (R + 2G + B)/4.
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
TEST(RayCaster, BricksOutliveTheFrameWithTheThreadsCells) {
  const auto v = Phantom({30, 28, 26}, VoxelType::kU16, 4000);
  const auto file = Compress(v, 0.07);
  const CompressedSource src(file->volume());
  auto req = Request(40, 40, TransferFunction({{0, 0, 0, 0, 0}, {4000, 1, 1, 1, 0.5}}, {}));
  std::vector<std::unique_ptr<RenderThread>> state;
  FrameOptions o;
  o.threads = 1;
  o.thread_state = &state;
  const Frame first = RenderFrame(Scene(src, req), o);
  EXPECT_GT(first.counters.bricks_assembled, 0u);
  const Frame again = RenderFrame(Scene(src, req), o);
  EXPECT_EQ(again.counters.bricks_assembled, 0u);
  EXPECT_EQ(again.pixels, first.pixels);
  req.camera.azimuth_deg = 90;
  req.tf.set_shading({true, 0.3, 0.7, 0.2, 20});  // shaded frames share them too
  const Frame turned = RenderFrame(Scene(src, req), o);
  const Frame fresh = Render(src, req, 16, 1);
  EXPECT_LT(turned.counters.bricks_assembled, fresh.counters.bricks_assembled);
  EXPECT_EQ(std::memcmp(turned.pixels.data(), fresh.pixels.data(), fresh.pixels.size() * 4), 0);
}

// A brick holds its own cell's voxels and gets each part of its +1 apron (from a neighbouring
// cell) only when a sample reads it. Here every ray stops at its first sample, at voxel plane 0
// of the cells it enters: the cells behind are never decoded (their apron parts are never
// read), so the frame decodes the cells holding its samples and, for the bricks at the far x
// and y faces (assembled whole: their apron is clamped), the ones behind those.
TEST(RayCaster, RaysStoppingInACellDoNotDecodeTheCellsBehindIt) {
  const int64_t n = 64;
  const auto v = MakeVolume({n, n, n}, VoxelType::kU16, [](int64_t x, int64_t y, int64_t z, int) {
    return static_cast<double>(1000 + (x * 7 + y * 13 + z * 5) % 50);
  });
  const auto file = Compress(v, 0.07);
  const CompressedSource src(file->volume());
  for (const double azimuth : {0.0, 90.0, 180.0, 270.0}) {
    auto req = Request(96, 96, Constant(0, 65535, 1.0));
    req.camera.azimuth_deg = azimuth;
    req.track_visible_cells = true;
    Frame one;
    {
      ScopedOneRayMarchForTesting one_ray;
      one = Render(src, req, 16, 1);
    }
    const Frame packets = Render(src, req, 16, 1);
    // 16 × 16 cells hold the samples; the far faces' bricks add at most 31 (az 0 and 90: 287;
    // a brick assembled with its whole apron decodes 512).
    EXPECT_EQ(one.cells_with_visible_samples, 256u) << azimuth;
    EXPECT_LE(one.counters.cells_decoded, 256u + 31u) << azimuth;
    EXPECT_EQ(packets.counters.cells_decoded, one.counters.cells_decoded) << azimuth;
    EXPECT_EQ(packets.pixels, one.pixels) << azimuth;
  }
}

// A farm worker's thread renders tiles of several jobs, one after the other, with one tile
// worker per job over the thread's cells and bricks. A job's next tile must not trust a brick
// that another job's tiles replaced. Here job A's rays start inside the volume and stop in their
// first cell (everything is opaque), which stays A's current cell between its tiles, while job
// B sees through the whole 96³ volume: 3.4 times as many cells as the bricks have slots.
TEST(RayCaster, TileWorkersSharingAThreadsBricksRenderTheirOwnPixels) {
  std::mt19937 rng(5);  // noise: no two bricks alike
  const auto v = MakeVolume({96, 96, 96}, VoxelType::kU16, [&](int64_t, int64_t, int64_t, int) {
    return static_cast<double>(rng() % 4001);
  });
  const DenseSource src(v);
  for (const bool one_ray : {true, false})
    for (bool shade : {true, false}) {
      SCOPED_TRACE(std::string(one_ray ? "one ray at a time" : "packets") +
                   (shade ? ", shaded" : ""));
      std::unique_ptr<ScopedOneRayMarchForTesting> march;
      if (one_ray) march = std::make_unique<ScopedOneRayMarchForTesting>();
      auto tf = TransferFunction({{0, 0, 0, 0, 1}, {4000, 1, 1, 1, 1}}, {});
      tf.set_shading({shade, 0.3, 0.7, 0.2, 20});
      auto ra = Request(24, 24, tf);
      ra.camera = {10, 5, 8, 60};  // perspective, the eye inside the volume
      auto rb = Request(32, 32, TransferFunction({{0, 1, 1, 1, 0.01}, {4000, 1, 1, 1, 0.01}}, {}));
      rb.ert = 1;
      rb.step = 1;
      rb.camera.azimuth_deg = 90;
      rb.camera.elevation_deg = 30;
      const Scene sa(src, ra), sb(src, rb);
      const auto cells = src.OpenThread(size_t{16} << 20);
      TileWorker wa(sa, cells.get()), wb(sb, cells.get());
      const Frame fresh = Render(src, ra, 16, 1);
      std::vector<float> px(3), b_frame(32 * 32 * 3);
      int wrong = 0;
      for (int y = 0; y < 24; y += 5)
        for (int x = 0; x < 24; x += 5) {
          for (int again = 0; again < 2; ++again) {
            wa.RenderTile({x, y, x + 1, y + 1}, px.data());
            wrong += std::memcmp(px.data(), &fresh.pixels[(y * 24 + x) * 3], 12) != 0;
            wb.RenderTile({0, 0, 32, 32}, b_frame.data());  // B's whole frame: every cell
          }
        }
      EXPECT_EQ(wrong, 0) << "pixels of 50 renders";
      EXPECT_GT(wb.TakeCounters().bricks_assembled, 40000u);  // slots were reused, many times
    }
}

TEST(RayCaster, BadRequestsAreRefused) {
  const auto v = Phantom({8, 8, 8}, VoxelType::kU8, 255);
  const DenseSource ds(v);
  auto bad = [&](auto mutate) {
    auto req = Request(8, 8, Constant(0, 255, 0.1));
    mutate(req);
    EXPECT_THROW(Scene(ds, req), zc::Error);
  };
  bad([](RenderRequest& r) { r.width = 0; });
  bad([](RenderRequest& r) { r.height = -3; });
  bad([](RenderRequest& r) { r.step = 0; });
  bad([](RenderRequest& r) { r.step = -1; });
  bad([](RenderRequest& r) { r.ert = 0; });
  bad([](RenderRequest& r) { r.camera.elevation_deg = 91; });
  bad([](RenderRequest& r) { r.camera.zoom = 0; });
  bad([](RenderRequest& r) { r.background = {2, 0, 0}; });
}

}  // namespace
}  // namespace zc::render
