// A tile's first stop on a worker (docs/design.md §6): its job. The master sends a job's request
// with its first tile on the connection; the job's scene is built once its volume is cached (or,
// for a redistribute job, once its partition is ready) and the tile goes on to the render
// pool. Tiles whose volume is still on its way wait here and go on when it arrives. io thread.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "proto/zerocast.pb.h"
#include "worker/partitions.h"
#include "worker/render_pool.h"
#include "worker/volume_cache.h"

namespace zc::worker {

class JobScenes {
 public:
  using Send = std::function<void(const proto::Envelope& message)>;  // to the master
  using Log = std::function<void(const std::string& line)>;
  JobScenes(VolumeCache& cache, Partitions& partitions, RenderPool& pool,
            Partitions::ReportError report, Send send, Log log);

  // A tile from the master, for the connection of this generation.
  void OnTile(const proto::TileAssignment& tile, uint64_t generation);
  // The volume `sha` (or a part of it) is ready: the tiles that waited for it go on.
  void Release(const std::string& sha, uint64_t generation);
  // The volume `sha` cannot be had: the tiles that waited for it are dropped and their jobs
  // reported failed, with `why`.
  void Fail(const std::string& sha, const std::string& why);
  // Drops waiting tiles of these attempts; returns how many.
  size_t Revoke(const std::set<uint64_t>& attempts);
  // The master says the job ended: its request and scene go (tiles of it still queued or
  // rendering keep their JobRender alive until they are done; their revocations follow).
  void Forget(uint64_t job);
  void Clear();  // the connection is gone
  size_t held() const { return jobs_.size(); }

 private:
  void Submit(std::shared_ptr<JobRender> job, uint32_t tile, uint64_t attempt,
              render::TileRect rect, const std::string& sha, uint64_t generation);
  // Builds the job's source and scene when its volume (or part) is ready. kDropped: the tile
  // cannot be rendered (the master has been told, or the job is unknown).
  enum class Readiness { kReady, kWait, kDropped };
  Readiness Prepare(JobRender& job, const std::string& sha);

  VolumeCache& cache_;
  Partitions& partitions_;
  RenderPool& pool_;
  Partitions::ReportError report_;
  Send send_;
  Log log_;
  std::map<uint64_t, std::shared_ptr<JobRender>> jobs_;
  std::map<uint64_t, proto::JobSubmit> requests_;
  std::map<std::string, std::vector<RenderTask>> waiting_;  // tiles waiting for a volume
  uint64_t last_serial_ = 0;                                // JobRender::serial of the last job
};

}  // namespace zc::worker
