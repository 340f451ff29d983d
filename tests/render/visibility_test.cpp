#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <utility>
#include <vector>

#include "common/codec/decode.h"
#include "common/render/frame_renderer.h"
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

TEST(Skipping, VisibilityIsReusedOnlyWhenItStillHolds) {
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
TEST(Skipping, SkippingIsExactAtStepsOnCellBoundaries) {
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
TEST(Skipping, CellRangesHoldWhatTheirSamplesRead) {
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
TEST(Skipping, UncompressedCellsAndRangesAreTheVolumes) {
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
TEST(Skipping, VisibilityIsEachRegionsRangeAgainstTheTable) {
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
TEST(Skipping, RaysStoppingInACellDoNotDecodeTheCellsBehindIt) {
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

}  // namespace
}  // namespace zc::render
