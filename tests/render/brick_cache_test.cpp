#include "common/render/brick_cache.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "common/render/volume_source.h"
#include "tests/render/render_test_util.h"
#include "tests/support/test_volumes.h"

namespace zc::render {
namespace {

using volume::VoxelType;

// The classification value of voxel (i, j, k), indices clamped to the volume, as the bricks
// hold it (data units in float; RGB: the luma).
float ClassValue(const volume::Volume& v, int64_t i, int64_t j, int64_t k) {
  const auto& d = v.dims;
  const int64_t idx =
      v.Index(std::clamp<int64_t>(i, 0, d[0] - 1), std::clamp<int64_t>(j, 0, d[1] - 1),
              std::clamp<int64_t>(k, 0, d[2] - 1));
  if (v.channels == 1) return static_cast<float>(v.DataValue(idx));
  return static_cast<float>(
      (v.StoredValue(idx, 0) + 2 * v.StoredValue(idx, 1) + v.StoredValue(idx, 2)) * 0.25);
}

std::vector<volume::Volume> TestVolumes() {
  std::mt19937 rng(17);
  const auto noise = [&](int64_t, int64_t, int64_t, int) {
    return static_cast<double>(std::uniform_int_distribution<int>(0, 3000)(rng));
  };
  std::vector<volume::Volume> v;
  v.push_back(zc::test::MakeVolume({19, 13, 22}, VoxelType::kU16, noise));
  v.back().rescale_slope = 0.5;
  v.back().rescale_intercept = -7;
  v.push_back(zc::test::MakeVolume({16, 16, 16}, VoxelType::kI16, noise));
  v.push_back(zc::test::MakeVolume({1, 5, 3}, VoxelType::kF32, noise));
  v.push_back(zc::test::MakeVolume(
      {9, 10, 7}, VoxelType::kU8,
      [&](int64_t, int64_t, int64_t, int) { return double(rng() % 256); }, 3));
  return v;
}

// Every cell's brick holds voxels 4c .. 4c + 4 per axis, clamped to the volume, once its parts
// are filled (the parts at hand come with the brick, the others when read).
TEST(Bricks, HoldTheirCellsVoxelsAndTheApronClampedToTheVolume) {
  for (const auto& v : TestVolumes()) {
    SCOPED_TRACE(std::to_string(v.dims[0]) + "x" + std::to_string(v.dims[1]) + "x" +
                 std::to_string(v.dims[2]) + (v.channels == 3 ? " rgb" : ""));
    const DenseSource src(v);
    const auto thread = src.OpenThread(size_t{1} << 20);
    Bricks bricks(src, *thread, false);
    const int vpv = src.values_per_voxel();
    for (int64_t cz = 0; cz * 4 < v.dims[2]; ++cz)
      for (int64_t cy = 0; cy * 4 < v.dims[1]; ++cy)
        for (int64_t cx = 0; cx * 4 < v.dims[0]; ++cx) {
          const size_t slot = bricks.Get(cx, cy, cz);
          ASSERT_TRUE(bricks.Holds(slot, bricks.CellKey(cx, cy, cz)));
          bricks.EnsureParts(slot, cx, cy, cz, kAllParts);
          ASSERT_EQ(bricks.parts(slot), kAllParts);
          const float* b = bricks.values() + slot * kBrickVoxels * vpv;
          for (int z = 0; z < kBrickEdge; ++z)
            for (int y = 0; y < kBrickEdge; ++y)
              for (int x = 0; x < kBrickEdge; ++x) {
                const float got = b[(x + kBrickEdge * (y + kBrickEdge * z)) * vpv + vpv - 1];
                ASSERT_EQ(got, ClassValue(v, 4 * cx + x, 4 * cy + y, 4 * cz + z))
                    << "cell " << cx << "," << cy << "," << cz << " voxel " << x << "," << y << ","
                    << z;
              }
        }
  }
}

// A brick's central differences are v(i + 1) − v(i − 1) along each axis for each of its
// voxels, indices clamped to the volume (the gradient a shaded sample interpolates), from the
// compressed source as from the uncompressed one (a lossless file: the same voxels). A brick's
// voxels past the volume's far faces are read with weight 0 only (a sample's base voxel there
// is the last, its fraction 0), and left out.
TEST(Bricks, GradientsAreTheVoxelsCentralDifferencesClampedToTheVolume) {
  for (const auto& v : TestVolumes()) {
    SCOPED_TRACE(std::to_string(v.dims[0]) + "x" + std::to_string(v.dims[1]) + "x" +
                 std::to_string(v.dims[2]) + (v.channels == 3 ? " rgb" : ""));
    const DenseSource dense(v);
    const auto file = test::Compress(v, 1.0);
    const CompressedSource compressed(file->volume());
    std::vector<const VolumeSource*> sources{&dense};
    if (v.type != VoxelType::kF32) sources.push_back(&compressed);  // f32: 16-bit fixed point
    for (const VolumeSource* src : sources) {
      SCOPED_TRACE(src == &dense ? "uncompressed" : "compressed");
      const auto thread = src->OpenThread(size_t{1} << 20);
      Bricks bricks(*src, *thread, true);
      int checked = 0;
      for (int64_t cz = 0; cz * 4 < v.dims[2]; ++cz)
        for (int64_t cy = 0; cy * 4 < v.dims[1]; ++cy)
          for (int64_t cx = 0; cx * 4 < v.dims[0]; ++cx) {
            const size_t slot = bricks.Get(cx, cy, cz);
            EXPECT_FALSE(bricks.HasGradients(slot));
            bricks.BuildGradients(slot, cx, cy, cz);
            ASSERT_TRUE(bricks.HasGradients(slot));
            const float* g = bricks.gradients() + slot * kBrickVoxels * kGradientStride;
            for (int z = 0; z < kBrickEdge; ++z)
              for (int y = 0; y < kBrickEdge; ++y)
                for (int x = 0; x < kBrickEdge; ++x, g += kGradientStride) {
                  const int64_t i = 4 * cx + x, j = 4 * cy + y, k = 4 * cz + z;
                  if (i >= v.dims[0] || j >= v.dims[1] || k >= v.dims[2]) continue;
                  ASSERT_EQ(g[0], ClassValue(v, i + 1, j, k) - ClassValue(v, i - 1, j, k));
                  ASSERT_EQ(g[1], ClassValue(v, i, j + 1, k) - ClassValue(v, i, j - 1, k));
                  ASSERT_EQ(g[2], ClassValue(v, i, j, k + 1) - ClassValue(v, i, j, k - 1));
                  ++checked;
                }
          }
      EXPECT_GT(checked, 0);
    }
  }
}

// A slot that takes another cell's brick no longer claims the old cell's differences.
TEST(Bricks, ASlotsNewBrickNeedsItsOwnGradients) {
  const auto v = zc::test::Phantom({40, 20, 20}, VoxelType::kU16, 4000);
  const DenseSource src(v);
  const auto thread = src.OpenThread(size_t{1} << 20);
  Bricks bricks(src, *thread, true);
  const size_t slot = Bricks::LaneSlot(3);
  bricks.Assemble(slot, bricks.CellKey(1, 1, 1), 1, 1, 1);
  bricks.BuildGradients(slot, 1, 1, 1);
  EXPECT_TRUE(bricks.HasGradients(slot));
  bricks.Assemble(slot, bricks.CellKey(2, 1, 1), 2, 1, 1);
  EXPECT_FALSE(bricks.HasGradients(slot));
  bricks.Assemble(slot, bricks.CellKey(1, 1, 1), 1, 1, 1);  // the differences still there
  EXPECT_TRUE(bricks.HasGradients(slot));
  EXPECT_EQ(bricks.gradients_built(), 1u);
  EXPECT_EQ(bricks.assembled(), 3u);
}

// Parts arrive when a sample reads them: a fresh compressed source's brick holds its own cell
// and the parts whose cells are already decoded; filling one part decodes its cell alone.
TEST(Bricks, ApronPartsComeWhenReadAndDecodeOnlyTheirCell) {
  const auto v = zc::test::Phantom({48, 48, 48}, VoxelType::kU16, 4000);
  const auto file = test::Compress(v, 0.07);
  const CompressedSource src(file->volume());
  const auto thread = src.OpenThread(size_t{4} << 20);
  Bricks bricks(src, *thread, false);
  const size_t slot = bricks.Get(5, 5, 5);
  EXPECT_EQ(bricks.parts(slot), 0x01);
  EXPECT_EQ(thread->cells_decoded(), 1u);
  bricks.EnsureParts(slot, 5, 5, 5, PartsRead(4 * 5 + 3, 4 * 5, 4 * 5));  // +x: parts 0, 1
  EXPECT_EQ(bricks.parts(slot), 0x03);
  EXPECT_EQ(thread->cells_decoded(), 2u);
  // The brick of the cell after on x finds its own cell decoded, and this cell's brick its.
  const size_t next = bricks.Get(6, 5, 5);
  EXPECT_EQ(bricks.parts(next), 0x01);
  EXPECT_EQ(thread->cells_decoded(), 2u);
}

}  // namespace
}  // namespace zc::render
