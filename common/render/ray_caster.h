// The ray caster: docs/design.md §3 image formation over a VolumeSource, tile by tile.
//
//   Scene scene(source, request);          // immutable: camera, baked TF, visibility masks
//   TileWorker worker(scene);              // one per thread: caches and counters
//   worker.RenderTile(rect, pixels);       // deterministic: same pixels for any tiling
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "common/render/camera.h"
#include "common/render/transfer_function.h"
#include "common/render/volume_source.h"

namespace zc::render {

struct RenderRequest {
  int width = 512, height = 512;
  CameraParams camera;
  TransferFunction tf;  // shading settings inside
  double step = 0.5;    // in units of min(spacing)
  double ert = 0.99;    // early ray termination threshold; >= 1 disables it
  std::array<float, 3> background{0, 0, 0};
  bool alpha = false;    // RGBA with associated alpha, no background
  bool skipping = true;  // empty-space skipping (an optimization: same pixels)
  size_t cell_cache_bytes = size_t{16} << 20;
  // Benchmarks: remember which cells hold a sample with α′ > 0 (TileWorker::visible_cells).
  bool track_visible_cells = false;
};

// The distance between samples along a ray: step in units of the smallest voxel spacing.
inline double SampleDelta(double step, const std::array<double, 3>& spacing) {
  return step * std::min({spacing[0], spacing[1], spacing[2]});
}

// The widest packet of rays a TileWorker made afterwards may trace together: 16 (AVX-512 F, DQ,
// BW and VL, where the CPU has them), 8 (AVX2, where it has that), 4 (SSE4.1) or 1 (one ray at
// a time). Every width gives the same pixels and counters (tests compare them); the default,
// 16, is the fastest the CPU runs.
void SetMaxPacketLanes(int lanes);
// The widest packet this build and CPU can run (16, 8, 4 or 1).
int CpuPacketLanes();
// A packet whose rays' sample indices span this many or more (INT32_MAX: what 32-bit lane
// indices hold) is traced ray by ray. Tests lower it to reach that path.
void SetPacketIndexSpanForTesting(int64_t span);

// Throws zc::Error naming the flag for steps, sizes, ert or background out of range.
void ValidateRequest(const RenderRequest& request);

struct TileRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // half-open pixel rectangle
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

struct TileCounters {
  uint64_t samples = 0;                 // samples evaluated and composited
  uint64_t samples_skipped = 0;         // samples inside the volume skipped as empty space
  uint64_t cells_decoded = 0;           // cache misses of the decoded-cell cache
  uint64_t cache_hits = 0;              // decoded-cell cache hits
  uint64_t rays_terminated = 0;         // rays stopped early by --ert
  uint64_t bricks_assembled = 0;        // 5³ sample bricks built from decoded cells
  uint64_t packets_traced_as_rays = 0;  // ray packets whose indices overflow 32-bit lanes
  TileCounters& operator+=(const TileCounters& o) {
    bricks_assembled += o.bricks_assembled;
    packets_traced_as_rays += o.packets_traced_as_rays;
    samples += o.samples;
    samples_skipped += o.samples_skipped;
    cells_decoded += o.cells_decoded;
    cache_hits += o.cache_hits;
    rays_terminated += o.rays_terminated;
    return *this;
  }
};

// Which blocks, supercells and cells of a source hold a value that the sampler's table can make
// visible (each region's range includes its one-voxel rim). It depends on the source, on
// skipping and on which table entries have α > 0 over the table's value range — not on the
// camera, the colours or the image — so successive frames can share one (a worker's jobs of
// the same volume and opacity do). The source is identified by address: keep a Visibility no
// longer than its source.
class Visibility {
 public:
  Visibility(const VolumeSource& source, const BakedTransferFunction& table, bool skipping);
  bool Matches(const VolumeSource& source, const BakedTransferFunction& table, bool skipping) const;

  bool BlockVisible(int64_t block) const {
    return (block_visible_[block >> 6] >> (block & 63)) & 1;
  }
  bool SupercellVisible(int64_t block, int s) const { return (supercell_visible_[block] >> s) & 1; }
  bool CellVisible(int64_t block, int c) const { return (cell_visible_[block] >> c) & 1; }
  // The same answers by cell of the cell grid, key cx + gx·(cy + gy·cz) (gx, gy: 4 per block):
  // 0 when the cell is visible, else the log2 edge of the invisible region holding it (4 for
  // its block, 3 for its supercell, 2 for the cell alone). One load where a ray enters a cell.
  int InvisibleShift(int64_t cell_key) const { return cell_shift_[cell_key]; }

 private:
  static std::vector<uint8_t> VisibleEntries(const BakedTransferFunction& table);
  const VolumeSource* source_;
  bool skipping_;
  double vmin_, vmax_;
  std::vector<uint8_t> visible_entries_;  // α > 0 per table entry: all the key needs
  std::vector<uint64_t> block_visible_;
  std::vector<uint8_t> supercell_visible_;
  std::vector<uint64_t> cell_visible_;
  std::vector<uint8_t> cell_shift_;
};

class Scene {
 public:
  // `reuse`: a previous scene's visibility, used when it matches this request (else computed).
  Scene(const VolumeSource& source, const RenderRequest& request,
        std::shared_ptr<const Visibility> reuse = nullptr);
  const VolumeSource& source() const { return source_; }
  const RenderRequest& request() const { return request_; }
  const Camera& camera() const { return camera_; }
  const BakedTransferFunction& table() const { return table_; }
  double delta() const { return delta_; }
  int channels() const { return request_.alpha ? 4 : 3; }
  bool BlockVisible(int64_t block) const { return vis_->BlockVisible(block); }
  bool SupercellVisible(int64_t block, int s) const { return vis_->SupercellVisible(block, s); }
  bool CellVisible(int64_t block, int c) const { return vis_->CellVisible(block, c); }
  int InvisibleShift(int64_t cell_key) const { return vis_->InvisibleShift(cell_key); }
  const std::shared_ptr<const Visibility>& visibility() const { return visibility_; }

 private:
  const VolumeSource& source_;
  RenderRequest request_;
  Camera camera_;
  BakedTransferFunction table_;
  double delta_;
  std::shared_ptr<const Visibility> visibility_;
  const Visibility* vis_;
};

class TileWorker {
 public:
  explicit TileWorker(const Scene& scene);
  // Uses a caller-owned SourceThread of the scene's source (it must outlive this worker), so
  // decoded cells stay cached across scenes of the same volume (a worker's successive jobs).
  TileWorker(const Scene& scene, SourceThread* shared_cells);
  ~TileWorker();
  // Writes rect.width() × rect.height() × scene.channels() floats, rows top to bottom.
  void RenderTile(const TileRect& rect, float* pixels);
  // Counters since construction (or the last TakeCounters).
  TileCounters TakeCounters();
  // With RenderRequest::track_visible_cells: bit (block · 64 + cell) set for every cell that
  // held the base voxel of a sample with α′ > 0.
  const std::vector<uint64_t>& visible_cells() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  uint64_t taken_decoded_ = 0, taken_hits_ = 0;
};

}  // namespace zc::render
