// Redistribute jobs on a worker (the baseline the paper argues against; docs/farm.md): each
// job's partition plan, the part of the volume this worker serves (decoded on a thread of its
// own and published on its cell server) and the source that fetches the other parts' cells
// from their owners. The latest two parts are kept. io thread only, but for the decoders.
#pragma once

#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "common/net/asio.h"
#include "common/redist/cell_peer.h"
#include "common/redist/partitioned_source.h"
#include "proto/zerocast.pb.h"
#include "worker/volume_cache.h"

namespace zc::worker {

// A redistribute job's view of a volume: this worker's decoded part (if it has one) and the
// source that fetches the other parts' cells from their owners.
struct PartitionedVolume {
  std::string key;  // volume, part and peers (one plan's)
  std::string sha;
  std::shared_ptr<LoadedVolume> volume;
  std::shared_ptr<const redist::OwnedCells> owned;
  std::unique_ptr<redist::PartitionedSource> source;
  std::shared_ptr<const render::Visibility> visibility;
};

struct PartitionContext {
  std::string token, name;  // for the cell servers
  int decode_threads = 1;
  redist::CellServer* cell_server = nullptr;  // --peers; null: this worker serves no part
};

class Partitions {
 public:
  using ReportError =
      std::function<void(uint64_t job, proto::ErrorCode code, const std::string& message)>;
  using Log = std::function<void(const std::string& line)>;
  // `ready(sha)` is called (io thread) when a part of volume `sha` has been decoded.
  Partitions(net::asio::io_context& io, VolumeCache& cache, PartitionContext context,
             ReportError report, std::function<void(const std::string& sha)> ready, Log log);
  ~Partitions();  // joins the decoders

  // A job's plan, from the master: kept for its tiles; a member starts preparing its part.
  void OnPlan(const proto::PartitionPlan& plan);
  const proto::PartitionPlan* PlanOf(uint64_t job) const;
  // The plan's part, ready to render from; null while the volume is fetched or the part
  // decoded (`ready` follows). Throws zc::Error for a plan it cannot follow.
  std::shared_ptr<PartitionedVolume> Prepare(const proto::PartitionPlan& plan);
  // The volume is cached: plans that waited for it go on.
  void OnVolumeCached(const std::string& sha);
  // The volume cannot be cached: the plans that waited for it fail their jobs, with `why`.
  void OnVolumeFailed(const std::string& sha, const std::string& why);
  void Forget(uint64_t job);
  void Clear();  // the connection is gone: its plans go

 private:
  std::shared_ptr<PartitionedVolume> Add(std::shared_ptr<PartitionedVolume> entry);
  void Decode(std::shared_ptr<PartitionedVolume> entry, redist::PeerPlan plan, uint64_t job);

  net::asio::io_context& io_;
  VolumeCache& cache_;
  PartitionContext context_;
  ReportError report_;
  std::function<void(const std::string&)> ready_;
  Log log_;
  std::map<uint64_t, proto::PartitionPlan> job_plans_;
  std::deque<std::shared_ptr<PartitionedVolume>> parts_;                    // the latest few, ready
  std::map<std::string, std::vector<proto::PartitionPlan>> plans_waiting_;  // for their volume
  std::set<std::string> decoding_;                                          // plan keys
  std::vector<std::thread> decoders_;
};

}  // namespace zc::worker
