// Renders a whole frame locally: a dynamic pool of tiles over threads (one RenderThread each).
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "common/render/ray_caster.h"

namespace zc::render {

struct FrameOptions {
  int tile_width = 16, tile_height = 16;
  int threads = 0;  // 0 = hardware threads
  // Called after each tile with (tiles done, tiles total), from the rendering threads.
  std::function<void(int64_t, int64_t)> progress;
  // Optional per-thread state that outlives the frame (decoded cells and bricks of the scene's
  // source, which must outlive it): grown to `threads` entries on first use and reused by
  // later frames, as a farm worker does. Entry i serves the frame's i-th TileQueue thread,
  // which starts where it did last frame.
  std::vector<std::unique_ptr<RenderThread>>* thread_state = nullptr;
};

struct Frame {
  int width = 0, height = 0, channels = 3;
  FloatBuffer pixels;  // rows top to bottom, channels interleaved
  TileCounters counters;
  int64_t tiles = 0;
  uint64_t cells_with_visible_samples = 0;  // with RenderRequest::track_visible_cells
};

// The tiles of a frame, row-major.
std::vector<TileRect> SplitIntoTiles(int width, int height, int tile_width, int tile_height);

// The order in which a frame's threads take its tiles (RenderFrame's dynamic pool). Threads
// work in pairs on contiguous bands of tiles, one from each end, so each thread's private cell
// cache sees a compact part of the volume and a pair's caches meet along one line only (two
// threads: one band, two ends; the head with an opaque TF then decodes 1.57 cells per visible
// cell instead of 1.64, 1.50 on one thread). A thread whose band is done takes tiles from the
// far end of the largest remaining band. Thread-safe; each tile is handed out once.
class TileQueue {
 public:
  TileQueue(int64_t tiles, int threads);
  // The next tile for `thread` (0 ≤ thread < threads), or −1 when none is left.
  int64_t Next(int thread);

 private:
  struct Band {
    int64_t front, back;  // remaining tiles [front, back)
  };
  std::vector<Band> bands_;
  std::mutex mutex_;
};

Frame RenderFrame(const Scene& scene, const FrameOptions& options);

// 1 for each tile none of whose pixels' rays has a sample inside the volume: the renderer would
// write the background (0 with alpha) into every pixel of it and count nothing. It is the
// renderer's own per-pixel test (an empty SampleIndexRange), so a farm master can fill these
// tiles itself without changing a pixel. `delta` is the sample spacing (step × min spacing).
// Tiles far outside the box's projected image (by two pixels) are flagged without tracing;
// the others get the per-pixel test. Same result as BackgroundTilesPerPixel; 4.1 ms -> 0.31 ms
// for a zoomed 512x1024 frame of 8x8 tiles (zerocast-bench simulate prints both).
std::vector<uint8_t> BackgroundTiles(const Camera& camera, double delta,
                                     const std::vector<TileRect>& tiles);
// The reference: the per-pixel test on every pixel of every tile.
std::vector<uint8_t> BackgroundTilesPerPixel(const Camera& camera, double delta,
                                             const std::vector<TileRect>& tiles);

}  // namespace zc::render
