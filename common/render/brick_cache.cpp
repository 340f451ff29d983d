#include "common/render/brick_cache.h"

#include <algorithm>
#include <bit>

#include <hwy/highway.h>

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
    cache.gradients = AllocateLarge((slots * kBrickVoxels * kGradientStride + 1) * sizeof(float),
                                    /*zeroed=*/true);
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

namespace {

constexpr int kWindow = kBrickEdge + 2;  // voxels 4c − 1 .. 4c + 5 per axis
using Window = float[kWindow][kWindow][kWindow];

namespace hn = hwy::HWY_NAMESPACE;

// Window voxels [from, to) per axis, all in one cell: its values at local coordinates l, the
// classification value in data units as the bricks hold it. Rows of a cell's four voxels are
// one vector.
template <int kVpv>
void CopyCellRun(const float* values, const int (&l)[3][kWindow], const int (&from)[3],
                 const int (&to)[3], float scale, float offset, Window& window) {
  const hn::FixedTag<float, 4> d4;
  const bool whole_rows = kVpv == 1 && to[0] - from[0] == 4;  // local x 0..3
  for (int z = from[2]; z < to[2]; ++z)
    for (int y = from[1]; y < to[1]; ++y) {
      const float* row = values + (4 * l[1][y] + 16 * l[2][z]) * kVpv + kVpv - 1;
      float* out = window[z][y];
      if (whole_rows) {
        hn::StoreU(hn::Add(hn::Mul(hn::LoadU(d4, row), hn::Set(d4, scale)), hn::Set(d4, offset)),
                   d4, out + from[0]);
        continue;
      }
      for (int x = from[0]; x < to[0]; ++x) out[x] = row[l[0][x] * kVpv] * scale + offset;
    }
}

}  // namespace

// Window voxels x0 .. x0 + kNx − 1 of rows y0 .. y0 + ny − 1 and planes z0 .. z0 + nz − 1, all
// in one cell, from its local voxel (lx0, ly0, lz0) on (no clamping).
template <int kVpv, int kNx>
void CopyCellBox(const float* values, const int (&window0)[3], const int (&local0)[3], int ny,
                 int nz, float scale, float offset, Window& window) {
  const hn::FixedTag<float, 4> d4;
  const auto scale_v = hn::Set(d4, scale), offset_v = hn::Set(d4, offset);
  const float* in_plane = values + (local0[0] + 4 * local0[1] + 16 * local0[2]) * kVpv + kVpv - 1;
  for (int z = 0; z < nz; ++z, in_plane += 16 * kVpv) {
    const float* in = in_plane;
    float* out = &window[window0[2] + z][window0[1]][window0[0]];
    for (int y = 0; y < ny; ++y, in += 4 * kVpv, out += kWindow) {
      if constexpr (kVpv == 1 && kNx == 4)
        hn::StoreU(hn::Add(hn::Mul(hn::LoadU(d4, in), scale_v), offset_v), d4, out);
      else
        for (int x = 0; x < kNx; ++x) out[x] = in[x * kVpv] * scale + offset;
    }
  }
}

void Bricks::BuildGradients(size_t slot, int64_t cx, int64_t cy, int64_t cz) {
  ++gradients_built_;
  // The classification values (data units, as the value bricks hold them) of the 7³ voxels
  // 4c − 1 .. 4c + 5 per axis, clamped to the volume, gathered cell by cell.
  Window window;
  const int64_t c[3] = {cx, cy, cz};
  const float scale = source_.value_scale(), offset = source_.value_offset();
  const int64_t blocks_x = cell_grid_[0] / 4, blocks_y = cell_grid_[1] / 4;
  const auto cell_values = [&](int64_t gx, int64_t gy, int64_t gz) {
    const int64_t block = (gx >> 2) + blocks_x * ((gy >> 2) + blocks_y * (gz >> 2));
    return thread_.Cell(block, codec::CellIndex(static_cast<int>(gx & 3), static_cast<int>(gy & 3),
                                                static_cast<int>(gz & 3)));
  };
  if (4 * cx >= 1 && 4 * cy >= 1 && 4 * cz >= 1 && 4 * cx + 5 <= n_[0] - 1 &&
      4 * cy + 5 <= n_[1] - 1 && 4 * cz + 5 <= n_[2] - 1) {
    // Inside the volume: per axis, window 0 is the cell before's last voxel, 1..4 the cell's
    // own, 5..6 the cell after's first two. The differences read only voxels with at most one
    // coordinate outside 1..5, so the seven cells before on two axes or three are not needed.
    constexpr int kWindow0[3] = {0, 1, 5}, kLocal0[3] = {3, 0, 0}, kCount[3] = {1, 4, 2};
    for (int dz = 0; dz < 3; ++dz)
      for (int dy = 0; dy < 3; ++dy)
        for (int dx = 0; dx < 3; ++dx) {
          if ((dx == 0) + (dy == 0) + (dz == 0) >= 2) continue;
          const float* values = cell_values(cx + dx - 1, cy + dy - 1, cz + dz - 1);
          const int w0[3] = {kWindow0[dx], kWindow0[dy], kWindow0[dz]};
          const int l0[3] = {kLocal0[dx], kLocal0[dy], kLocal0[dz]};
          const int ny = kCount[dy], nz = kCount[dz];
          if (vpv_ == 1) {
            if (dx == 0) CopyCellBox<1, 1>(values, w0, l0, ny, nz, scale, offset, window);
            if (dx == 1) CopyCellBox<1, 4>(values, w0, l0, ny, nz, scale, offset, window);
            if (dx == 2) CopyCellBox<1, 2>(values, w0, l0, ny, nz, scale, offset, window);
          } else {
            if (dx == 0) CopyCellBox<4, 1>(values, w0, l0, ny, nz, scale, offset, window);
            if (dx == 1) CopyCellBox<4, 4>(values, w0, l0, ny, nz, scale, offset, window);
            if (dx == 2) CopyCellBox<4, 2>(values, w0, l0, ny, nz, scale, offset, window);
          }
        }
  } else {
    // At a face: along each axis the clamped coordinates fall into at most three cells, in
    // runs [start[a][r], start[a][r + 1]).
    int64_t cell_of[3][kWindow];
    int local[3][kWindow];
    int start[3][4], runs[3];
    for (int a = 0; a < 3; ++a) {
      runs[a] = 0;
      for (int w = 0; w < kWindow; ++w) {
        const int64_t g = std::clamp<int64_t>(4 * c[a] + w - 1, 0, n_[a] - 1);
        cell_of[a][w] = g >> 2;
        local[a][w] = static_cast<int>(g & 3);
        if (w == 0 || cell_of[a][w] != cell_of[a][w - 1]) start[a][runs[a]++] = w;
      }
      start[a][runs[a]] = kWindow;
    }
    for (int rz = 0; rz < runs[2]; ++rz)
      for (int ry = 0; ry < runs[1]; ++ry)
        for (int rx = 0; rx < runs[0]; ++rx) {
          const int from[3] = {start[0][rx], start[1][ry], start[2][rz]};
          const int to[3] = {start[0][rx + 1], start[1][ry + 1], start[2][rz + 1]};
          const float* values =  // copied before the next call
              cell_values(cell_of[0][from[0]], cell_of[1][from[1]], cell_of[2][from[2]]);
          if (vpv_ == 1)
            CopyCellRun<1>(values, local, from, to, scale, offset, window);
          else
            CopyCellRun<4>(values, local, from, to, scale, offset, window);
        }
  }
  // Per voxel of the brick, v(i + 1) − v(i − 1) along x, y and z: a row's first four voxels
  // in vectors, then its fifth.
  const hn::FixedTag<float, 4> d4;
  float* out = gradients_ + slot * kBrickVoxels * kGradientStride;
  for (int z = 0; z < kBrickEdge; ++z)
    for (int y = 0; y < kBrickEdge; ++y, out += kBrickEdge * kGradientStride) {
      const float* row = window[z + 1][y + 1];
      const float *y_lo = window[z + 1][y], *y_hi = window[z + 1][y + 2];
      const float *z_lo = window[z][y + 1], *z_hi = window[z + 2][y + 1];
      hn::StoreInterleaved3(hn::Sub(hn::LoadU(d4, row + 2), hn::LoadU(d4, row)),
                            hn::Sub(hn::LoadU(d4, y_hi + 1), hn::LoadU(d4, y_lo + 1)),
                            hn::Sub(hn::LoadU(d4, z_hi + 1), hn::LoadU(d4, z_lo + 1)), d4, out);
      out[12] = row[6] - row[4];
      out[13] = y_hi[5] - y_lo[5];
      out[14] = z_hi[5] - z_lo[5];
    }
  gradient_keys_[slot] = keys_[slot];
}

}  // namespace zc::render
