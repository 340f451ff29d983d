#include "common/render/frame_renderer.h"

#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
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

namespace {

// The box's image in plane coordinates (a, b) of docs/design.md §3: a bounding rectangle of the
// projected corners, widened by two pixels. Every ray whose (a, b) lies outside it misses the
// box by far more than rounding could change (the hit set is the projection of a convex box:
// inside the corners' hull). `valid` is false when no such bound exists (perspective with the
// box reaching the eye's plane, or the eye inside the box).
struct ImageBound {
  bool valid = false;
  double a0 = 0, a1 = 0, b0 = 0, b1 = 0;
};

ImageBound BoxImage(const Camera& camera) {
  const WorldFrame& frame = camera.frame();
  const Vec3d lo = frame.voxel_box_min(), hi = frame.voxel_box_max();
  const Vec3d d = camera.view_dir(), r = camera.right(), u = camera.up();
  ImageBound bound;
  bound.a0 = bound.b0 = std::numeric_limits<double>::infinity();
  bound.a1 = bound.b1 = -std::numeric_limits<double>::infinity();
  for (int c = 0; c < 8; ++c) {
    const Vec3d p = frame.ToWorld({c & 1 ? hi.x : lo.x, c & 2 ? hi.y : lo.y, c & 4 ? hi.z : lo.z});
    double a = 0, b = 0;
    if (camera.perspective()) {
      const Vec3d v = p - camera.eye();
      const double z = Dot(d, v);
      if (!(z > 1e-9 * camera.radius())) return {};  // behind or beside the eye: no bound
      a = Dot(r, v) / z;
      b = Dot(u, v) / z;
    } else {
      a = Dot(r, p - camera.center());
      b = Dot(u, p - camera.center());
    }
    bound.a0 = std::min(bound.a0, a);
    bound.a1 = std::max(bound.a1, a);
    bound.b0 = std::min(bound.b0, b);
    bound.b1 = std::max(bound.b1, b);
  }
  const double margin = 2 * camera.pixel_scale();
  bound.a0 -= margin;
  bound.a1 += margin;
  bound.b0 -= margin;
  bound.b1 += margin;
  bound.valid = std::isfinite(bound.a0) && std::isfinite(bound.a1) && std::isfinite(bound.b0) &&
                std::isfinite(bound.b1);
  return bound;
}

// The renderer's own test: no pixel's ray has a sample inside the box (in the voxel
// coordinates the ray caster computes).
bool TileMisses(const Camera& camera, double delta, const TileRect& t) {
  const WorldFrame& frame = camera.frame();
  const Vec3d lo = frame.voxel_box_min(), hi = frame.voxel_box_max();
  for (int y = t.y0; y < t.y1; ++y)
    for (int x = t.x0; x < t.x1; ++x) {
      const VoxelRay vr = ToVoxelRay(frame, camera.PixelRay(x, y), delta);
      if (!SampleIndexRange(vr.AsRay(), lo, hi, 1.0).empty()) return false;
    }
  return true;
}

}  // namespace

std::vector<uint8_t> BackgroundTiles(const Camera& camera, double delta,
                                     const std::vector<TileRect>& tiles) {
  std::vector<uint8_t> background(tiles.size(), 0);
  const ImageBound bound = BoxImage(camera);
  // Plane coordinates of pixel centers, as the camera computes them (docs/design.md §3).
  const double scale = camera.pixel_scale(), w2 = camera.width() / 2.0, h2 = camera.height() / 2.0;
  const auto a_of = [&](int x) { return ((x + 0.5) - w2) * scale; };
  const auto b_of = [&](int y) { return (h2 - (y + 0.5)) * scale; };
  for (size_t i = 0; i < tiles.size(); ++i) {
    const TileRect& t = tiles[i];
    if (bound.valid && (a_of(t.x1 - 1) < bound.a0 || a_of(t.x0) > bound.a1 ||
                        b_of(t.y0) < bound.b0 || b_of(t.y1 - 1) > bound.b1)) {
      background[i] = 1;  // far outside the box's image: no ray of it can reach the box
      continue;
    }
    background[i] = TileMisses(camera, delta, t);  // near or inside the image
  }
  return background;
}

std::vector<uint8_t> BackgroundTilesPerPixel(const Camera& camera, double delta,
                                             const std::vector<TileRect>& tiles) {
  std::vector<uint8_t> background(tiles.size(), 0);
  for (size_t i = 0; i < tiles.size(); ++i) background[i] = TileMisses(camera, delta, tiles[i]);
  return background;
}

TileQueue::TileQueue(int64_t tiles, int threads) {
  const int count = (std::max(1, threads) + 1) / 2;
  bands_.resize(static_cast<size_t>(count));
  for (int b = 0; b < count; ++b) bands_[b] = {tiles * b / count, tiles * (b + 1) / count};
}

int64_t TileQueue::Next(int thread) {
  std::lock_guard lock(mutex_);
  Band& own = bands_[static_cast<size_t>(thread / 2)];
  if (own.front < own.back) return thread % 2 == 0 ? own.front++ : --own.back;
  Band* victim = nullptr;
  for (Band& b : bands_)
    if (b.back - b.front > (victim ? victim->back - victim->front : 0)) victim = &b;
  return victim ? --victim->back : -1;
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
  const int threads =
      static_cast<int>(std::min<int64_t>(options.threads > 0 ? options.threads : HardwareThreads(),
                                         std::max<int64_t>(1, frame.tiles)));
  TileQueue queue(frame.tiles, threads);
  std::vector<std::unique_ptr<RenderThread>> own;
  std::vector<std::unique_ptr<RenderThread>>& state =
      options.thread_state ? *options.thread_state : own;
  if (state.size() < static_cast<size_t>(threads)) state.resize(static_cast<size_t>(threads));
  std::vector<TileCounters> counters(static_cast<size_t>(threads));
  std::vector<std::vector<uint64_t>> visible_cells(static_cast<size_t>(threads));
  std::atomic<int64_t> done{0};
  ParallelForWithThread(threads, threads, [&](int64_t body, int) {
    // By body, not by OS thread: a loaded machine may run both bodies on one thread, one after
    // the other, and body b is TileQueue thread b every frame and starts on the same tiles, so
    // its cells are the ones it used last frame (whichever OS thread runs it; one at a time).
    auto& thread = state[static_cast<size_t>(body)];
    if (!thread) thread = std::make_unique<RenderThread>();
    // The scene is the caller's: no tile worker outlives the frame, not even a failed one.
    struct ReleaseAtEnd {
      RenderThread& thread;
      const Scene& scene;
      ~ReleaseAtEnd() { thread.Release(scene); }
    } release{*thread, scene};
    TileWorker& worker = thread->Worker(scene);
    std::vector<float> px;
    for (int64_t t = queue.Next(static_cast<int>(body)); t >= 0;
         t = queue.Next(static_cast<int>(body))) {
      const TileRect& r = tiles[t];
      px.resize(static_cast<size_t>(r.width()) * r.height() * frame.channels);
      worker.RenderTile(r, px.data());
      for (int y = 0; y < r.height(); ++y)
        std::copy_n(px.data() + static_cast<size_t>(y) * r.width() * frame.channels,
                    static_cast<size_t>(r.width()) * frame.channels,
                    frame.pixels.data() +
                        (static_cast<size_t>(r.y0 + y) * req.width + r.x0) * frame.channels);
      const int64_t d = ++done;
      if (options.progress) options.progress(d, frame.tiles);
    }
    counters[static_cast<size_t>(body)] = worker.TakeCounters();
    visible_cells[static_cast<size_t>(body)] = worker.visible_cells();
  });
  std::vector<uint64_t> visible;
  for (size_t b = 0; b < counters.size(); ++b) {
    frame.counters += counters[b];
    const auto& v = visible_cells[b];
    if (visible.size() < v.size()) visible.resize(v.size(), 0);
    for (size_t i = 0; i < v.size(); ++i) visible[i] |= v[i];
  }
  for (uint64_t bits : visible)
    frame.cells_with_visible_samples += static_cast<uint64_t>(std::popcount(bits));
  return frame;
}

}  // namespace zc::render
