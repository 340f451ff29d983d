#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <random>
#include <thread>
#include <vector>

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

TEST(FrameRenderer, TileSizeAndThreadsDoNotChangeAPixel) {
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
TEST(FrameRenderer, FrameCountersDoNotDependOnHowThreadsRanTheBodies) {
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
TEST(FrameRenderer, TileQueueHandsOutEveryTileOnceInBandsFromBothEnds) {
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
TEST(FrameRenderer, BackgroundTilesAreExactlyTheTilesThatMissTheVolume) {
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
TEST(FrameRenderer, BackgroundTilesEqualThePerPixelTestForRandomCameras) {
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

TEST(FrameRenderer, BricksOutliveTheFrameWithTheThreadsCells) {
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
TEST(FrameRenderer, TileWorkersSharingAThreadsBricksRenderTheirOwnPixels) {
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

TEST(FrameRenderer, BadRequestsAreRefused) {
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
