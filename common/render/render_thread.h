// What one rendering thread keeps between tiles, frames and jobs: per volume source its
// decoded cells and bricks (a SourceThread), and per scene a tile worker over them. Built here
// for every renderer of tiles: the local frame (RenderFrame), the farm worker's render threads
// and the farm simulator.
//
//   RenderThread state;                            // one per thread, used by it alone
//   state.Worker(scene).RenderTile(rect, pixels);  // the same cells for every scene of a source
#pragma once

#include <cstdint>
#include <map>
#include <memory>

#include "common/render/tile_worker.h"

namespace zc::render {

class RenderThread {
 public:
  static constexpr size_t kSources = 2;  // sources whose cells are kept
  static constexpr size_t kWorkers = 5;  // scenes whose tile workers are kept

  // This thread's cells of `source`, opened on first use with `cache_bytes`. A third source
  // drops the other two (and the tile workers that borrow their cells). `keep` is held as long
  // as the cells are: whatever owns the source, if the caller does not.
  SourceThread& Cells(const VolumeSource& source, size_t cache_bytes,
                      std::shared_ptr<const void> keep = nullptr);

  // The tile worker of `scene` on this thread, made on first use over Cells(scene.source()) and
  // kept for the scene's later tiles (the oldest of more than kWorkers goes first). `keep` is
  // held as long as the worker is: it keeps the scene alive, or is null when the caller
  // releases the worker (Release) before the scene goes. (Cells(source, bytes, owner) first
  // keeps the source's owner with its cells.)
  TileWorker& Worker(const Scene& scene, std::shared_ptr<const void> keep = nullptr);

  // Drops the scene's tile worker, if any (its frame is done, or a tile of it failed).
  void Release(const Scene& scene);

 private:
  struct Cached {
    std::shared_ptr<const void> keep;
    std::unique_ptr<SourceThread> cells;
  };
  struct Kept {
    std::shared_ptr<const void> keep;
    std::unique_ptr<TileWorker> worker;
  };
  std::map<const VolumeSource*, Cached> cells_;
  std::map<uint64_t, Kept> workers_;  // by Scene::id(), in order of creation
};

}  // namespace zc::render
