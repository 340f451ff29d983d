#include "master/dispatcher.h"

namespace zc::master {

Dispatcher::Dispatcher(farm::TileScheduler& scheduler, PeerRegistry& peers, JobTable& jobs,
                       Send send)
    : scheduler_(scheduler), peers_(peers), jobs_(jobs), send_(std::move(send)) {}

void Dispatcher::Dispatch(Clock::time_point now, WorkerId only) {
  assignments_.clear();
  if (only)
    scheduler_.DispatchTo(only, now, assignments_);
  else
    scheduler_.Dispatch(now, assignments_);
  // The scheduler lists each worker's tiles together: one message per worker and burst.
  for (size_t i = 0; i < assignments_.size();) {
    const WorkerId id = assignments_[i].worker;
    Peer* worker = peers_.Worker(id);
    proto::Envelope e;
    auto* batch = e.mutable_tile_assignments();
    for (; i < assignments_.size() && assignments_[i].worker == id; ++i)
      if (Job* job = jobs_.Find(assignments_[i].job); job && worker) {
        job->Dispatched(now);
        Assign(*worker, *job, assignments_[i], *batch->add_tiles());
      }
    if (batch->tiles_size() > 0) {
      batch->set_result_batch(static_cast<uint32_t>(scheduler_.WorkerStatsOf(id).refill));
      for (const uint64_t job : worker->jobs_ended) batch->add_ended_jobs(job);
      worker->jobs_ended.clear();
      send_(*worker, e);
    }
  }
  // Tiles taken from deeper queues, and tiles of jobs that ended: one message per worker.
  revocations_.clear();
  scheduler_.TakeRevocations(revocations_);
  for (size_t i = 0; i < revocations_.size();) {
    const WorkerId id = revocations_[i].worker;
    proto::Envelope e;
    auto* revoke = e.mutable_tile_revoke();
    for (; i < revocations_.size() && revocations_[i].worker == id; ++i)
      revoke->add_attempts(revocations_[i].attempt);
    if (Peer* worker = peers_.Worker(id)) {
      worker->tiles_revoked += static_cast<uint64_t>(revoke->attempts_size());
      send_(*worker, e);
    }
  }
}

void Dispatcher::EndJob(uint64_t id) {
  scheduler_.RemoveJob(id);
  for (const auto& [worker_id, worker] : peers_.workers())
    if (worker->jobs_sent.erase(id)) worker->jobs_ended.push_back(id);
}

void Dispatcher::Assign(Peer& worker, const Job& job,
                        const farm::TileScheduler::Assignment& assignment,
                        proto::TileAssignment& tile) {
  const auto& rect = job.tiles[assignment.tile];
  tile.set_job_id(job.id);
  tile.set_tile_index(assignment.tile);
  tile.set_x0(static_cast<uint32_t>(rect.x0));
  tile.set_y0(static_cast<uint32_t>(rect.y0));
  tile.set_x1(static_cast<uint32_t>(rect.x1));
  tile.set_y1(static_cast<uint32_t>(rect.y1));
  tile.set_attempt(assignment.attempt);
  if (worker.jobs_sent.insert(job.id).second) {
    tile.set_volume_sha256(job.volume.sha256);
    *tile.mutable_request() = job.request;
    if (!job.members.empty()) *tile.mutable_plan() = job.PlanFor(worker.worker_id);
  }
}

}  // namespace zc::master
