// One thread's renderer of a scene's tiles: docs/design.md §3's pixels, deterministic for any
// tiling.
//
//   TileWorker worker(scene, &cells);   // per thread; cells: the thread's SourceThread
//   worker.RenderTile(rect, pixels);
//
// Rays go through the packet kernel (packet_kernel.h) several at a time, as many as the CPU's
// vectors hold (chosen at run time), every lane doing the one-ray march's operations (ray_march.h)
// on its own ray: the same bits on every width.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/render/scene.h"
#include "common/render/volume_source.h"

namespace zc::render {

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
  uint64_t gradient_bricks = 0;         // bricks' central differences computed (shaded frames)
  uint64_t packets_traced_as_rays = 0;  // ray packets whose indices overflow 32-bit lanes
  TileCounters& operator+=(const TileCounters& o) {
    bricks_assembled += o.bricks_assembled;
    gradient_bricks += o.gradient_bricks;
    packets_traced_as_rays += o.packets_traced_as_rays;
    samples += o.samples;
    samples_skipped += o.samples_skipped;
    cells_decoded += o.cells_decoded;
    cache_hits += o.cache_hits;
    rays_terminated += o.rays_terminated;
    return *this;
  }
};

class TileWorker {
 public:
  explicit TileWorker(const Scene& scene);
  // Uses a caller-owned SourceThread of the scene's source (it must outlive this worker), so
  // decoded cells and bricks stay cached across scenes of the same volume (RenderThread).
  TileWorker(const Scene& scene, SourceThread* shared_cells);
  ~TileWorker();
  // Writes rect.width() × rect.height() × scene.channels() floats, rows top to bottom.
  void RenderTile(const TileRect& rect, float* pixels);
  // Counters since construction (or the last TakeCounters).
  TileCounters TakeCounters();
  // With RenderRequest::track_visible_cells: bit (block · 64 + cell) set for every cell that
  // held the base voxel of a sample with α′ > 0.
  const std::vector<uint64_t>& visible_cells() const;
  SourceThread& cells();
  // Rays traced together (1: one at a time) and the instruction set the packets use.
  int packet_lanes() const;
  const char* packet_target() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  uint64_t taken_decoded_ = 0, taken_hits_ = 0;
};

// Tests only: while one lives, tile workers made afterwards trace every ray alone (the one-ray
// march, the definition the packets are compared with).
class ScopedOneRayMarchForTesting {
 public:
  ScopedOneRayMarchForTesting();
  ~ScopedOneRayMarchForTesting();
  ScopedOneRayMarchForTesting(const ScopedOneRayMarchForTesting&) = delete;
  ScopedOneRayMarchForTesting& operator=(const ScopedOneRayMarchForTesting&) = delete;
};

// Tests only: while one lives, a packet whose rays' sample indices span `span` or more (normally
// what 32-bit lane indices hold, 2^31) is traced ray by ray.
class ScopedPacketIndexSpanForTesting {
 public:
  explicit ScopedPacketIndexSpanForTesting(int64_t span);
  ~ScopedPacketIndexSpanForTesting();
  ScopedPacketIndexSpanForTesting(const ScopedPacketIndexSpanForTesting&) = delete;
  ScopedPacketIndexSpanForTesting& operator=(const ScopedPacketIndexSpanForTesting&) = delete;

 private:
  int64_t previous_;
};

}  // namespace zc::render
