// Hands tiles out (docs/design.md §6): asks the scheduler which worker gets which tile now and
// turns its answer into one TileAssignments message per worker and burst, and one TileRevoke per
// worker for the tiles taken back. The policy itself is farm::TileScheduler's.
#pragma once

#include <functional>
#include <vector>

#include "common/farm/tile_scheduler.h"
#include "master/job_table.h"
#include "master/peer_registry.h"
#include "proto/zerocast.pb.h"

namespace zc::master {

class Dispatcher {
 public:
  using Send = std::function<void(Peer& worker, const proto::Envelope& message)>;
  Dispatcher(farm::TileScheduler& scheduler, PeerRegistry& peers, JobTable& jobs, Send send);

  // Tiles for every worker with credit, or for `only` (a worker whose results just came).
  void Dispatch(Clock::time_point now, WorkerId only = 0);
  // A job ended: its tiles leave the scheduler (which revokes those still out), and every
  // worker it was sent to is told to forget it with its next batch.
  void EndJob(uint64_t id);

 private:
  // One tile of an assignment message; the job's request and volume (and a redistribute job's
  // plan) go with its first tile on each connection only.
  void Assign(Peer& worker, const Job& job, const farm::TileScheduler::Assignment& assignment,
              proto::TileAssignment& tile);

  farm::TileScheduler& scheduler_;
  PeerRegistry& peers_;
  JobTable& jobs_;
  Send send_;
  std::vector<farm::TileScheduler::Assignment> assignments_;  // scratch
  std::vector<farm::TileScheduler::Revocation> revocations_;  // scratch
};

}  // namespace zc::master
