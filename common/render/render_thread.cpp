#include "common/render/render_thread.h"

#include <utility>

namespace zc::render {

SourceThread& RenderThread::Cells(const VolumeSource& source, size_t cache_bytes,
                                  std::shared_ptr<const void> keep) {
  auto it = cells_.find(&source);
  if (it == cells_.end()) {
    if (cells_.size() >= kSources) {
      workers_.clear();  // they borrow the cells about to go
      cells_.clear();
    }
    it = cells_.emplace(&source, Cached{std::move(keep), source.OpenThread(cache_bytes)}).first;
  }
  return *it->second.cells;
}

TileWorker& RenderThread::Worker(const Scene& scene, std::shared_ptr<const void> keep) {
  if (auto it = workers_.find(scene.id()); it != workers_.end()) return *it->second.worker;
  SourceThread& cells = Cells(scene.source(), scene.request().cell_cache_bytes);
  if (workers_.size() >= kWorkers) workers_.erase(workers_.begin());  // the oldest scene's
  auto worker = std::make_unique<TileWorker>(scene, &cells);
  return *workers_.emplace(scene.id(), Kept{std::move(keep), std::move(worker)})
              .first->second.worker;
}

void RenderThread::Release(const Scene& scene) {
  workers_.erase(scene.id());
}

}  // namespace zc::render
