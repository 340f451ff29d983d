#include "common/render/tile_worker.h"

#include <algorithm>
#include <atomic>
#include <cstdint>

#include "common/render/march_context.h"
#include "common/render/packet_kernel.h"
#include "common/render/packet_lanes.h"
#include "common/render/ray_march.h"

namespace zc::render {
namespace {

std::atomic<int> g_one_ray_march_for_testing{0};
std::atomic<int64_t> g_packet_index_span{INT32_MAX};

// A frame (or a job's frame) starts on the thread: its cache may resize here.
SourceThread* Started(SourceThread* thread) {
  thread->FrameStart();
  return thread;
}

}  // namespace

int64_t PacketIndexSpan() {
  return g_packet_index_span.load(std::memory_order_relaxed);
}

ScopedOneRayMarchForTesting::ScopedOneRayMarchForTesting() {
  ++g_one_ray_march_for_testing;
}
ScopedOneRayMarchForTesting::~ScopedOneRayMarchForTesting() {
  --g_one_ray_march_for_testing;
}

ScopedPacketIndexSpanForTesting::ScopedPacketIndexSpanForTesting(int64_t span)
    : previous_(g_packet_index_span.exchange(span)) {}
ScopedPacketIndexSpanForTesting::~ScopedPacketIndexSpanForTesting() {
  g_packet_index_span.store(previous_);
}

struct TileWorker::Impl {
  Impl(const Scene& scene, SourceThread* shared)
      : owned(shared ? nullptr : scene.source().OpenThread(scene.request().cell_cache_bytes)),
        thread(Started(shared ? shared : owned.get())),
        m(scene, *thread) {
    // Packets need 32-bit base voxels (every dimension below 2^31).
    if (m.narrow && g_one_ray_march_for_testing.load() == 0)
      kernel = ChoosePacketKernel(m.vpv, m.shade);
  }
  std::unique_ptr<SourceThread> owned;
  SourceThread* thread;
  MarchContext m;
  PacketKernel kernel;
  uint64_t taken_assembled = 0, taken_gradients = 0;
};

TileWorker::TileWorker(const Scene& scene) : TileWorker(scene, nullptr) {}
TileWorker::TileWorker(const Scene& scene, SourceThread* shared_cells)
    : impl_(std::make_unique<Impl>(scene, shared_cells)),
      taken_decoded_(impl_->thread->cells_decoded()),
      taken_hits_(impl_->thread->cell_hits()) {}
TileWorker::~TileWorker() = default;

void TileWorker::RenderTile(const TileRect& rect, float* pixels) {
  MarchContext& m = impl_->m;
  const int ch = m.scene.channels();
  m.ForgetCurrentBrick();  // another worker of the thread may have replaced it
  const size_t stride = static_cast<size_t>(rect.width()) * ch;
  if (const PacketKernel& k = impl_->kernel; k.render) {
    for (int y = rect.y0; y < rect.y1; y += k.pixels_high)
      for (int x = rect.x0; x < rect.x1; x += k.pixels_wide) {
        const PacketRect packet{x,
                                y,
                                std::min(k.pixels_wide, rect.x1 - x),
                                std::min(k.pixels_high, rect.y1 - y),
                                k.pixels_wide,
                                pixels + static_cast<size_t>(y - rect.y0) * stride +
                                    static_cast<size_t>(x - rect.x0) * ch,
                                stride,
                                ch};
        k.render(m, packet);
      }
    return;
  }
  float px[4];
  for (int y = rect.y0; y < rect.y1; ++y)
    for (int x = rect.x0; x < rect.x1; ++x) {
      MarchRay(m, x, y, px);
      float* out = pixels + static_cast<size_t>(y - rect.y0) * stride +
                   static_cast<size_t>(x - rect.x0) * ch;
      for (int c = 0; c < ch; ++c) out[c] = px[c];
    }
}

const std::vector<uint64_t>& TileWorker::visible_cells() const {
  return impl_->m.visible;
}

SourceThread& TileWorker::cells() {
  return *impl_->thread;
}

int TileWorker::packet_lanes() const {
  return impl_->kernel.render ? impl_->kernel.lanes : 1;
}

const char* TileWorker::packet_target() const {
  return impl_->kernel.render ? impl_->kernel.target : "one ray at a time";
}

TileCounters TileWorker::TakeCounters() {
  Impl& i = *impl_;
  TileCounters c = i.m.counters;
  c.cells_decoded = i.thread->cells_decoded() - taken_decoded_;
  c.cache_hits = i.thread->cell_hits() - taken_hits_;
  c.bricks_assembled = i.m.bricks.assembled() - i.taken_assembled;
  c.gradient_bricks = i.m.bricks.gradients_built() - i.taken_gradients;
  taken_decoded_ = i.thread->cells_decoded();
  taken_hits_ = i.thread->cell_hits();
  i.taken_assembled = i.m.bricks.assembled();
  i.taken_gradients = i.m.bricks.gradients_built();
  i.m.counters = {};
  return c;
}

}  // namespace zc::render
