#include "common/render/brick_cache.h"

#include <algorithm>
#include <bit>

#include "common/codec/format.h"
#include "common/render/volume_source.h"

namespace zc::render {

Bricks::Bricks(const VolumeSource& source, SourceThread& thread, bool gradients)
    : source_(source), thread_(thread), vpv_(source.values_per_voxel()), n_(source.dims()) {
  const auto bc = source.block_counts();
  cell_grid_ = {bc[0] * 4, bc[1] * 4, bc[2] * 4};
  BrickCache& cache = thread.bricks();
  const size_t slots = kSlots + kLaneSlots + 1;  // shared, private per lane, zeros
  if (cache.keys.empty()) {
    cache.keys.assign(slots, -1);
    cache.parts.assign(slots, 0);
    // Zeros until a brick is built: a packet's idle lane reads its last brick, parts not yet
    // filled included. Scalar: 1.97 MiB, about one huge page.
    cache.values = AllocateLarge(slots * kBrickVoxels * vpv_ * sizeof(float), /*zeroed=*/true);
  }
  if (gradients && cache.gradient_keys.empty()) {
    cache.gradient_keys.assign(slots, -1);
    cache.gradients =
        AllocateLarge(slots * kBrickVoxels * kGradientStride * sizeof(float), /*zeroed=*/true);
  }
  keys_ = cache.keys.data();
  parts_ = cache.parts.data();
  values_ = reinterpret_cast<float*>(cache.values.get());
  if (gradients) {
    gradient_keys_ = cache.gradient_keys.data();
    gradients_ = reinterpret_cast<float*>(cache.gradients.get());
  }
}

void Bricks::Assemble(size_t slot, int64_t key, int64_t cx, int64_t cy, int64_t cz) {
  ++assembled_;
  keys_[slot] = -1;  // a cell fetch that throws must not leave a half-written brick named
  float* brick = values_ + slot * kBrickVoxels * vpv_;
  if (vpv_ == 1 && 4 * cx + 4 <= n_[0] - 1 && 4 * cy + 4 <= n_[1] - 1 && 4 * cz + 4 <= n_[2] - 1) {
    // The apron parts whose cells are at hand (no decode) come now: a brick whose every part
    // holds values needs no check per sample (a warm frame fills almost every brick here).
    // All eight cells are found before any is read, their lines asked for at once: a brick's
    // cells lie anywhere in the cell cache, and reading them one after the other waited for
    // each in turn.
    const float* values[8];
    unsigned held = 0;
    for (int q = 0; q < 8; ++q) {
      int64_t block;
      int cell;
      PartCell(cell_grid_[0] / 4, cell_grid_[1] / 4, cx, cy, cz, q, &block, &cell);
      values[q] = q == 0 ? thread_.Cell(block, cell) : thread_.CellIfAtHand(block, cell);
      if (!values[q]) continue;
      held |= 1u << q;
      // Parts with dz = 0 read all four z-slices of 16 voxels (a line each); the others one.
      const int lines = q < 4 ? 4 : 1;
      for (int i = 0; i < lines; ++i) __builtin_prefetch(values[q] + 16 * i);
    }
    for (unsigned h = held; h; h &= h - 1) {
      const int q = std::countr_zero(h);
      CopyPart(values[q], brick, q);
    }
    parts_[slot] = static_cast<uint8_t>(held);
  } else {
    // At the far faces (coordinates clamped) and for RGB: the whole brick at once.
    parts_[slot] = kAllParts;
    const int64_t c[3] = {cx, cy, cz};
    int64_t voxel[3][kBrickEdge];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < kBrickEdge; ++b) voxel[a][b] = std::min(4 * c[a] + b, n_[a] - 1);
    const float scale = source_.value_scale(), offset = source_.value_offset();
    // Per axis, brick coordinates [0, split) come from the first cell, [split, 5) from the next.
    int split[3];
    for (int a = 0; a < 3; ++a) {
      split[a] = kBrickEdge;
      for (int b = 0; b < kBrickEdge; ++b)
        if ((voxel[a][b] >> 2) != (voxel[a][0] >> 2)) {
          split[a] = b;
          break;
        }
    }
    const int64_t blocks_x = cell_grid_[0] / 4, blocks_y = cell_grid_[1] / 4;
    for (int dz = 0; dz < 2; ++dz)
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const int bx0 = dx ? split[0] : 0, bx1 = dx ? kBrickEdge : split[0];
          const int by0 = dy ? split[1] : 0, by1 = dy ? kBrickEdge : split[1];
          const int bz0 = dz ? split[2] : 0, bz1 = dz ? kBrickEdge : split[2];
          if (bx0 >= bx1 || by0 >= by1 || bz0 >= bz1) continue;
          const int64_t vx = voxel[0][bx0], vy = voxel[1][by0], vz = voxel[2][bz0];
          const int64_t block = (vx >> 4) + blocks_x * ((vy >> 4) + blocks_y * (vz >> 4));
          const int cell =
              codec::CellIndex(static_cast<int>((vx >> 2) & 3), static_cast<int>((vy >> 2) & 3),
                               static_cast<int>((vz >> 2) & 3));
          const float* values = thread_.Cell(block, cell);
          for (int bz = bz0; bz < bz1; ++bz)
            for (int by = by0; by < by1; ++by)
              for (int bx = bx0; bx < bx1; ++bx) {
                const int local = static_cast<int>((voxel[0][bx] & 3) + 4 * (voxel[1][by] & 3) +
                                                   16 * (voxel[2][bz] & 3));
                float* out = brick + (bx + kBrickEdge * (by + kBrickEdge * bz)) * vpv_;
                const float* in = values + local * vpv_;
                for (int ch = 0; ch + 1 < vpv_; ++ch) out[ch] = in[ch];
                out[vpv_ - 1] = in[vpv_ - 1] * scale + offset;
              }
        }
  }
  keys_[slot] = key;
}

void Bricks::FillParts(size_t slot, int64_t cx, int64_t cy, int64_t cz, unsigned missing) {
  float* brick = values_ + slot * kBrickVoxels;  // scalar bricks only miss parts
  for (; missing; missing &= missing - 1) {
    const int q = std::countr_zero(missing);
    int64_t block;
    int cell;
    PartCell(cell_grid_[0] / 4, cell_grid_[1] / 4, cx, cy, cz, q, &block, &cell);
    CopyPart(thread_.Cell(block, cell), brick, q);
    parts_[slot] = static_cast<uint8_t>(parts_[slot] | (1u << q));
  }
}

// Part q of a scalar brick clear of the volume's far faces (no clamping): cell
// (cx + dx, cy + dy, cz + dz) gives whole rows of 4 (or the one voxel of the apron), the same
// value · scale + offset per voxel.
void Bricks::CopyPart(const float* in_cell, float* brick, int q) const {
  const float scale = source_.value_scale(), offset = source_.value_offset();
  const int dx = q & 1, dy = q >> 1 & 1, dz = q >> 2 & 1;
  const int rows_y = dy ? 1 : 4, rows_z = dz ? 1 : 4;
  for (int lz = 0; lz < rows_z; ++lz)
    for (int ly = 0; ly < rows_y; ++ly) {
      const float* in = in_cell + 4 * ly + 16 * lz;
      float* out = brick + 4 * dx + kBrickEdge * (4 * dy + ly + kBrickEdge * (4 * dz + lz));
      if (dx) {
        out[0] = in[0] * scale + offset;
        continue;
      }
      for (int lx = 0; lx < 4; ++lx) out[lx] = in[lx] * scale + offset;
    }
}

void Bricks::BuildGradients(size_t slot, int64_t cx, int64_t cy, int64_t cz) {
  ++gradients_built_;
  // The classification values (data units, as the value bricks hold them) of the 7³ voxels
  // 4c − 1 .. 4c + 5 per axis, clamped to the volume, gathered cell by cell: along each axis
  // the clamped coordinates fall into at most three cells, in runs.
  constexpr int kW = kBrickEdge + 2;
  float window[kW][kW][kW];
  const int64_t c[3] = {cx, cy, cz};
  int64_t g[3][kW];
  for (int a = 0; a < 3; ++a)
    for (int w = 0; w < kW; ++w) g[a][w] = std::clamp<int64_t>(4 * c[a] + w - 1, 0, n_[a] - 1);
  // Runs [start[a][r], start[a][r + 1]) of window indices in one cell along axis a.
  int start[3][4], runs[3];
  for (int a = 0; a < 3; ++a) {
    runs[a] = 0;
    for (int w = 0; w < kW; ++w)
      if (w == 0 || (g[a][w] >> 2) != (g[a][w - 1] >> 2)) start[a][runs[a]++] = w;
    start[a][runs[a]] = kW;
  }
  const float scale = source_.value_scale(), offset = source_.value_offset();
  const int64_t blocks_x = cell_grid_[0] / 4, blocks_y = cell_grid_[1] / 4;
  for (int rz = 0; rz < runs[2]; ++rz)
    for (int ry = 0; ry < runs[1]; ++ry)
      for (int rx = 0; rx < runs[0]; ++rx) {
        const int64_t vx = g[0][start[0][rx]], vy = g[1][start[1][ry]], vz = g[2][start[2][rz]];
        const int64_t block = (vx >> 4) + blocks_x * ((vy >> 4) + blocks_y * (vz >> 4));
        const int cell =
            codec::CellIndex(static_cast<int>((vx >> 2) & 3), static_cast<int>((vy >> 2) & 3),
                             static_cast<int>((vz >> 2) & 3));
        const float* values = thread_.Cell(block, cell);  // copied before the next call
        for (int z = start[2][rz]; z < start[2][rz + 1]; ++z)
          for (int y = start[1][ry]; y < start[1][ry + 1]; ++y)
            for (int x = start[0][rx]; x < start[0][rx + 1]; ++x) {
              const int64_t local = (g[0][x] & 3) + 4 * (g[1][y] & 3) + 16 * (g[2][z] & 3);
              window[z][y][x] = values[local * vpv_ + vpv_ - 1] * scale + offset;
            }
      }
  float* out = gradients_ + slot * kBrickVoxels * kGradientStride;
  for (int z = 0; z < kBrickEdge; ++z)
    for (int y = 0; y < kBrickEdge; ++y)
      for (int x = 0; x < kBrickEdge; ++x, out += kGradientStride) {
        out[0] = window[z + 1][y + 1][x + 2] - window[z + 1][y + 1][x];
        out[1] = window[z + 1][y + 2][x + 1] - window[z + 1][y][x + 1];
        out[2] = window[z + 2][y + 1][x + 1] - window[z][y + 1][x + 1];
        out[3] = 0.0f;
      }
  gradient_keys_[slot] = keys_[slot];
}

}  // namespace zc::render
