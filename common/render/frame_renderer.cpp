#include "common/render/frame_renderer.h"

#include <atomic>
#include <memory>
#include <mutex>

#include "common/util/check.h"
#include "common/util/parallel.h"

namespace zc::render {

std::vector<TileRect> SplitIntoTiles(int width, int height, int tw, int th) {
  if (tw <= 0 || th <= 0) throw Error("--tile: width and height must be positive");
  std::vector<TileRect> tiles;
  for (int y = 0; y < height; y += th)
    for (int x = 0; x < width; x += tw)
      tiles.push_back({x, y, std::min(width, x + tw), std::min(height, y + th)});
  return tiles;
}

Frame RenderFrame(const Scene& scene, const FrameOptions& options) {
  const RenderRequest& req = scene.request();
  Frame frame;
  frame.width = req.width;
  frame.height = req.height;
  frame.channels = scene.channels();
  frame.pixels.resize(static_cast<size_t>(req.width) * req.height * frame.channels);
  const auto tiles = SplitIntoTiles(req.width, req.height, options.tile_width, options.tile_height);
  frame.tiles = static_cast<int64_t>(tiles.size());
  const int threads = options.threads > 0 ? options.threads : HardwareThreads();
  std::vector<std::unique_ptr<TileWorker>> workers(threads);
  std::atomic<int64_t> done{0};
  ParallelForWithThread(frame.tiles, threads, [&](int64_t t, int thread) {
    if (!workers[thread]) workers[thread] = std::make_unique<TileWorker>(scene);
    const TileRect& r = tiles[t];
    std::vector<float> px(static_cast<size_t>(r.width()) * r.height() * frame.channels);
    workers[thread]->RenderTile(r, px.data());
    for (int y = 0; y < r.height(); ++y)
      std::copy_n(px.data() + static_cast<size_t>(y) * r.width() * frame.channels,
                  static_cast<size_t>(r.width()) * frame.channels,
                  frame.pixels.data() + (static_cast<size_t>(r.y0 + y) * req.width + r.x0) * frame.channels);
    const int64_t d = ++done;
    if (options.progress) options.progress(d, frame.tiles);
  });
  for (auto& w : workers)
    if (w) frame.counters += w->TakeCounters();
  return frame;
}

}  // namespace zc::render
