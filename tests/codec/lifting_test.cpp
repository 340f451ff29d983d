// The lossy cell's reconstruction (lifting.h) treats the three axes alike: with values whose
// every split and correction is exact in float (integers, eighths, a weight of ½), permuting
// the axes of the input permutes the output, bit for bit. This is what catches a face filter
// or a transpose that reads the wrong voxels on one axis only.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "common/codec/lifting.h"

namespace zc::codec {
namespace {

// 27 cells × 8 groups (one channel) and a residual, for the cell at the grid's centre.
struct CellInput {
  std::array<std::array<float, 8>, 27> groups{};
  std::array<int32_t, 64> sums{};
};

// Axis permutation: output axis a reads input axis perm[a].
using Perm = std::array<int, 3>;

int Permuted(const Perm& perm, int x, int y, int z, int extent) {
  const int in[3] = {x, y, z};
  int out[3];
  for (int a = 0; a < 3; ++a) out[perm[a]] = in[a];
  return out[0] + extent * out[1] + extent * extent * out[2];
}

CellInput Permute(const CellInput& in, const Perm& perm) {
  CellInput out;
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 3; ++x)
        for (int gz = 0; gz < 2; ++gz)
          for (int gy = 0; gy < 2; ++gy)
            for (int gx = 0; gx < 2; ++gx)
              out.groups[static_cast<size_t>(x + 3 * y + 9 * z)]
                        [static_cast<size_t>(gx + 2 * gy + 4 * gz)] =
                  in.groups[static_cast<size_t>(Permuted(perm, x, y, z, 3))]
                           [static_cast<size_t>(Permuted(perm, gx, gy, gz, 2))];
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x)
        out.sums[static_cast<size_t>(x + 4 * y + 16 * z)] =
            in.sums[static_cast<size_t>(Permuted(perm, x, y, z, 4))];
  return out;
}

std::array<int32_t, 64> Reconstruct(const CellInput& in, const Deblocking& filter) {
  const int64_t c[3] = {5, 5, 5}, grid[3] = {11, 11, 11};
  Neighbourhood around(c, grid);
  EXPECT_TRUE(around.standard);
  for (size_t i = 0; i < 27; ++i) around.groups[i] = in.groups[i].data();
  std::array<int32_t, 64> out{};
  ReconstructPredicted(around, 0, in.sums.data(), filter, 0, 1 << 20, out.data());
  return out;
}

TEST(Lifting, PermutingTheAxesPermutesTheReconstructedCell) {
  std::mt19937 rng(7);
  // Steps small enough for the filter to act on some faces and not on others.
  std::uniform_int_distribution<int> group(900, 1100), sum(-64, 64);
  const Deblocking filter{40, 20, 8, 0.5f};
  for (int trial = 0; trial < 50; ++trial) {
    CellInput in;
    for (auto& cell : in.groups)
      for (float& g : cell) g = static_cast<float>(group(rng));
    for (int32_t& s : in.sums) s = 8 * sum(rng);  // residual sums / 8: whole voxel units
    const auto base = Reconstruct(in, filter);
    for (const Perm& perm : {Perm{1, 0, 2}, Perm{2, 1, 0}, Perm{0, 2, 1}, Perm{1, 2, 0}}) {
      const auto permuted = Reconstruct(Permute(in, perm), filter);
      for (int z = 0; z < 4; ++z)
        for (int y = 0; y < 4; ++y)
          for (int x = 0; x < 4; ++x)
            ASSERT_EQ(permuted[static_cast<size_t>(x + 4 * y + 16 * z)],
                      base[static_cast<size_t>(Permuted(perm, x, y, z, 4))])
                << "trial " << trial << " perm " << perm[0] << perm[1] << perm[2] << " voxel " << x
                << "," << y << "," << z;
    }
  }
}

// The filter changes voxels only on faces whose steps are artifact-sized: with it off the
// result is the prediction plus the residual; with it on, interior voxels are the same.
TEST(Lifting, TheFilterTouchesOnlyFaceVoxels) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> group(900, 1100);
  CellInput in;
  for (auto& cell : in.groups)
    for (float& g : cell) g = static_cast<float>(group(rng));
  const auto off = Reconstruct(in, Deblocking{});
  const auto on = Reconstruct(in, Deblocking{400, 200, 80, 0.5f});
  int changed = 0;
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x) {
        const size_t i = static_cast<size_t>(x + 4 * y + 16 * z);
        const bool face = x == 0 || x == 3 || y == 0 || y == 3 || z == 0 || z == 3;
        if (!face) {
          EXPECT_EQ(on[i], off[i]) << x << "," << y << "," << z;
        }
        changed += on[i] != off[i];
      }
  EXPECT_GT(changed, 0);
}

// Every cell of a small grid, interior and face alike: the neighbourhood's lattice follows the
// clamped global group indices, and the 27 averages gathered are the clamped neighbours' (the
// interior fast paths must agree with the definition).
TEST(Lifting, NeighbourhoodAndAveragesFollowTheClampedGridEverywhere) {
  const int64_t grid[3] = {4, 5, 6};
  const int channels = 2;
  std::vector<float> averages(static_cast<size_t>(grid[0] * grid[1] * grid[2] * channels));
  for (size_t i = 0; i < averages.size(); ++i) averages[i] = static_cast<float>(i) * 0.5f;
  int interior = 0;
  for (int64_t z = 0; z < grid[2]; ++z)
    for (int64_t y = 0; y < grid[1]; ++y)
      for (int64_t x = 0; x < grid[0]; ++x) {
        const int64_t c[3] = {x, y, z};
        const Neighbourhood around(c, grid);
        bool standard = true;
        int used[3] = {};
        for (int a = 0; a < 3; ++a)
          for (int l = 0; l < 6; ++l) {
            const int64_t g = std::clamp<int64_t>(2 * c[a] - 2 + l, 0, 2 * grid[a] - 1);
            ASSERT_EQ(around.offset[a][l], (g >> 1) - c[a]) << x << "," << y << "," << z;
            ASSERT_EQ(around.bit[a][l], g & 1) << x << "," << y << "," << z;
            used[a] |= 1 << (around.offset[a][l] + 1);
            standard &= around.offset[a][l] == l / 2 - 1 && around.bit[a][l] == (l & 1);
          }
        EXPECT_EQ(around.standard, standard);
        interior += standard;
        for (int i = 0; i < 27; ++i) {
          const bool needed =
              (used[0] >> (i % 3) & 1) && (used[1] >> (i / 3 % 3) & 1) && (used[2] >> (i / 9) & 1);
          EXPECT_EQ((around.needed >> i) & 1, needed ? 1u : 0u) << i;
        }
        for (int ch = 0; ch < channels; ++ch) {
          float got[27];
          GatherAverages27(averages.data(), grid, channels, ch, c, got);
          for (int i = 0; i < 27; ++i) {
            const int64_t nx = std::clamp<int64_t>(x + i % 3 - 1, 0, grid[0] - 1),
                          ny = std::clamp<int64_t>(y + i / 3 % 3 - 1, 0, grid[1] - 1),
                          nz = std::clamp<int64_t>(z + i / 9 - 1, 0, grid[2] - 1);
            ASSERT_EQ(
                got[i],
                averages[static_cast<size_t>((nx + grid[0] * (ny + grid[1] * nz)) * channels + ch)])
                << x << "," << y << "," << z << " neighbour " << i;
          }
        }
      }
  EXPECT_EQ(interior, 2 * 3 * 4);  // the cells off every face take the fast paths
}

}  // namespace
}  // namespace zc::codec
