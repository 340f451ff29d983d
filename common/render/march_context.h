// Internal to common/render: what a tile worker's rays share, whichever path traces them (the
// one-ray march of ray_march.h or the packet kernel of packet_kernel.h).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "common/codec/format.h"
#include "common/render/brick_cache.h"
#include "common/render/sample_kernels.h"
#include "common/render/scene.h"
#include "common/render/tile_worker.h"

namespace zc::render {

struct MarchContext {
  MarchContext(const Scene& scene, SourceThread& thread);

  const Scene& scene;
  const Camera& camera;
  const VoxelFrame& frame;
  const BakedTransferFunction::View table;
  const Vec3d box_min, box_max;  // the volume's box in voxel coordinates
  const int vpv;
  const std::array<int64_t, 3> n, block_counts;
  double top[3];              // n − 1 per axis: the clamp of voxel coordinates
  bool narrow;                // every dimension fits the packet kernel's 32-bit base voxels
  float ert;                  // +inf when early termination is off
  int32_t clear_entries = 0;  // table entries below it give α = 0 exactly
  const bool shade;
  const kernels::ShadingTerms shading;
  const std::array<float, 9> gradient_matrix;
  Bricks bricks;
  TileCounters counters;
  std::vector<uint64_t> visible;  // with RenderRequest::track_visible_cells

  // The one-ray march's cell of its last sample and that cell's brick slot.
  int64_t cur_cell[3] = {-1, -1, -1};
  size_t cur_slot = 0;
  // The one-ray march's current cell is no longer trusted (another tile worker of the thread,
  // or a packet's lanes, may have replaced its brick).
  void ForgetCurrentBrick() { cur_cell[0] = cur_cell[1] = cur_cell[2] = -1; }

  const uint8_t* const invisible_shift;  // Visibility::InvisibleShift by cell key
  int InvisibleShift(int64_t cx, int64_t cy, int64_t cz) const {
    return invisible_shift[bricks.CellKey(cx, cy, cz)];
  }
  // Records that cell (cx, cy, cz) holds the base voxel of a sample with α′ > 0.
  void MarkVisible(int64_t cx, int64_t cy, int64_t cz) {
    visible[static_cast<size_t>((cx >> 2) +
                                block_counts[0] * ((cy >> 2) + block_counts[1] * (cz >> 2)))] |=
        1ull << codec::CellIndex(static_cast<int>(cx & 3), static_cast<int>(cy & 3),
                                 static_cast<int>(cz & 3));
  }
  // Writes a ray's pixel from its sums: C + (1 − A)·background, or C and A with --alpha.
  void Finish(float cr, float cg, float cb, float ca, float* out) const {
    const RenderRequest& r = scene.request();
    if (r.alpha) {
      out[0] = cr;
      out[1] = cg;
      out[2] = cb;
      out[3] = ca;
    } else {
      out[0] = cr + (1.0f - ca) * r.background[0];
      out[1] = cg + (1.0f - ca) * r.background[1];
      out[2] = cb + (1.0f - ca) * r.background[2];
    }
  }
};

// A packet's pixels: lane l is pixel (x0 + l % pw, y0 + l / pw) if that lies within w × h,
// written at out + (l / pw)·row_stride + (l % pw)·channels.
struct PacketRect {
  int x0, y0, w, h, pw;
  float* out;
  size_t row_stride;
  int channels;
  bool Has(int l) const { return l % pw < w && l / pw < h; }
  int X(int l) const { return x0 + l % pw; }
  int Y(int l) const { return y0 + l / pw; }
  float* Out(int l) const {
    return out + static_cast<size_t>(l / pw) * row_stride + static_cast<size_t>(l % pw) * channels;
  }
};

}  // namespace zc::render
