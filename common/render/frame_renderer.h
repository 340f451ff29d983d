// Renders a whole frame locally: a dynamic pool of tiles over threads (one TileWorker each).
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "common/render/ray_caster.h"

namespace zc::render {

struct FrameOptions {
  int tile_width = 16, tile_height = 16;
  int threads = 0;  // 0 = hardware threads
  // Called after each tile with (tiles done, tiles total), from the rendering threads.
  std::function<void(int64_t, int64_t)> progress;
  // Optional per-thread decoded-cell caches that outlive the frame (of the scene's source):
  // grown to `threads` entries on first use and reused by later frames, as a farm worker does.
  std::vector<std::unique_ptr<SourceThread>>* thread_cells = nullptr;
};

struct Frame {
  int width = 0, height = 0, channels = 3;
  std::vector<float> pixels;  // rows top to bottom, channels interleaved
  TileCounters counters;
  int64_t tiles = 0;
  uint64_t cells_with_visible_samples = 0;  // with RenderRequest::track_visible_cells
};

// The tiles of a frame, row-major.
std::vector<TileRect> SplitIntoTiles(int width, int height, int tile_width, int tile_height);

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
