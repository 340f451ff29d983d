// The master's tile scheduling policy (docs/design.md §6) as pure computation: no sockets, no clock
// of its own. The master drives it with real time and real workers; the farm simulator
// (bench/farm_sim) drives the same class with virtual time and simulated workers.
//
// Policy: jobs run FIFO (an idle worker may start the next job's tiles); each job has a pool of
// tiles; a worker holds at most credits_per_thread × threads tiles at once; every hand-out gets
// a fresh attempt token, and a result is accepted only for an attempt issued to that worker for
// that tile, the first one per tile (later duplicates are dropped). A lost worker's tiles go back
// to the front of their pool; a lease expires after max(min_lease, lease_multiple × the worker's
// mean tile time). When a job has nothing pending but tiles still out, a worker with credit may
// get one of them a second time (never the one that holds it); optionally (steal_queued) a
// worker about to run dry first *takes* tiles from deeper queues, and their holders get a
// revocation. The tiles of a job that ends are revoked from every worker holding them.
// Optionally, near the end of the pools the window shrinks to the tiles left per thread
// (tail_credits_per_thread).
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <set>
#include <unordered_map>
#include <vector>

namespace zc::farm {

struct SchedulerOptions {
  int credits_per_thread = 8;
  // A worker that still holds tiles is refilled only once this many of its credits are free,
  // so tiles travel in bursts (fewer wake-ups per tile); 1 = at once, 0 = half its window.
  int refill_batch = 0;
  std::chrono::nanoseconds min_lease = std::chrono::seconds(10);
  double lease_multiple = 20.0;
  bool end_of_frame_duplicates = true;
  // Guided tail: once the pools run low, a worker may hold at most
  // max(tail_credits_per_thread, ceil(pending tiles / all workers' threads)) tiles per thread,
  // so the frame does not end with some workers' queues deep and others empty. 0 = off (full
  // windows to the end). The default, 1, was better or equal in every farm simulated
  // (docs/experiments.md has the figures).
  int tail_credits_per_thread = 1;
  // With nothing pending, a worker about to run dry (no more tiles than threads) first takes
  // tiles, up to two per thread, from workers that hold at least two more than it does: each
  // one the holder's newest (the likeliest still queued); the holder gets its credit back and
  // a revocation (TakeRevocations) telling it to drop the tile unless it has started it, and
  // whichever result comes first wins. With nothing to take it gets plain duplicates, up to
  // two per thread. Off (the default): any worker with credit gets duplicates, oldest tiles
  // first, and their holders render them too. Off by default because it pays only when the
  // master's cost per message is small (docs/experiments.md, "the end of a frame").
  bool steal_queued = false;
};

class TileScheduler {
 public:
  using TimePoint = std::chrono::steady_clock::time_point;
  using WorkerId = uint64_t;
  using JobId = uint64_t;

  struct Assignment {
    WorkerId worker = 0;
    JobId job = 0;
    uint32_t tile = 0;
    uint64_t attempt = 0;
    bool duplicate = false;  // the tile is already out with another worker
    bool stolen = false;     // taken from another worker, who got a revocation for it
  };
  enum class Outcome {
    kAccepted,  // first result for the tile: use its pixels
    kLate,      // the tile was already done (a duplicate lost the race, or the job is gone)
    kFenced,    // not an attempt this worker was given for this tile: ignore it
  };
  struct WorkerStats {
    int threads = 1;
    uint64_t tiles_done = 0;  // results accepted
    uint64_t tiles_late = 0;  // results that lost to a duplicate
    uint64_t in_flight = 0;   // tiles held now
    int refill = 1;           // tiles handed out at a time once it holds some
    double busy_seconds = 0;  // render time the worker reported
  };
  struct JobStats {
    uint32_t tiles = 0, done = 0, pending = 0;
    uint64_t issued = 0, duplicates_issued = 0, requeued = 0;
    uint64_t stolen = 0;  // second issues that took the tile from its holder (steal_queued)
  };
  // A worker should drop a tile it was given, unless it has started it: the tile was taken by
  // another worker, or its job ended. The worker's credit for it is already back.
  struct Revocation {
    WorkerId worker = 0;
    JobId job = 0;
    uint32_t tile = 0;
    uint64_t attempt = 0;
  };

  explicit TileScheduler(SchedulerOptions options = {});

  WorkerId AddWorker(int threads);
  // Forgets the worker; the unfinished tiles it held go back to the front of their pools.
  // Returns how many.
  size_t RemoveWorker(WorkerId worker);

  // Job ids are chosen by the caller and must increase (FIFO order is id order). Tiles with
  // done[t] != 0 (optional, one entry per tile) need no worker: the caller fills them.
  // `order` (optional): the order the pool hands tiles out, a permutation of 0..tiles-1
  // (default: index order).
  void AddJob(JobId job, uint32_t tiles, const std::vector<uint8_t>* done = nullptr,
              const std::vector<uint32_t>* order = nullptr);
  void RemoveJob(JobId job);  // finished, cancelled, or its client left

  // Hands tiles to every worker that has credit, appending to `out`.
  void Dispatch(TimePoint now, std::vector<Assignment>& out);
  // Hands tiles to one worker only (cheaper when a single worker got credit back).
  void DispatchTo(WorkerId worker, TimePoint now, std::vector<Assignment>& out);

  // A result arrived. Gives the worker its credit back (when it still held the tile).
  Outcome Complete(WorkerId worker, JobId job, uint32_t tile, uint64_t attempt,
                   double busy_seconds);

  // Moves the revocations made since the last call (by Dispatch, DispatchTo and RemoveJob)
  // to `out`, grouped by worker in the order they were made.
  void TakeRevocations(std::vector<Revocation>& out);

  // Tiles whose lease ran out go back to their pools (the worker's late result, if it comes
  // before another, still counts). Returns how many were requeued.
  size_t ExpireLeases(TimePoint now);

  bool HasJob(JobId job) const { return jobs_.count(job) != 0; }
  bool Finished(JobId job) const;
  JobStats JobStatsOf(JobId job) const;  // zeros for an unknown job
  WorkerStats WorkerStatsOf(WorkerId worker) const;
  size_t workers() const { return workers_.size(); }

 private:
  struct Worker {
    int threads = 1;
    int credit = 0, refill = 1;
    std::map<std::pair<JobId, uint32_t>, std::pair<TimePoint, uint64_t>> held;  // → leased, attempt
    WorkerStats stats;
  };
  struct Job {
    uint32_t tiles = 0;
    std::vector<uint8_t> done;
    std::vector<uint8_t> out;  // workers holding the tile now
    std::deque<uint32_t> pending;
    std::deque<uint32_t> stragglers;  // candidates for a second issue, once pending is empty
    bool stragglers_built = false;
    std::unordered_map<uint64_t, std::pair<uint32_t, WorkerId>> attempts;  // → tile, worker
    JobStats stats;
  };

  // The next tile for worker `w`; for a stolen one, `victim` is who holds it (else 0).
  // Steals only while `w` holds fewer than `steal_until` tiles.
  bool Next(WorkerId id, Worker& w, Assignment& a, WorkerId& victim, size_t steal_until);
  void Give(WorkerId id, Worker& w, JobId job_id, Job& job, uint32_t tile, TimePoint now,
            bool duplicate, std::vector<Assignment>& out);
  void Revoke(WorkerId id, Worker& w, JobId job_id, uint32_t tile, uint64_t attempt);
  void Requeue(JobId job, uint32_t tile);

  SchedulerOptions options_;
  std::map<WorkerId, Worker> workers_;
  std::set<WorkerId> hungry_;  // workers with credit > 0
  std::map<JobId, Job> jobs_;
  std::vector<Revocation> revocations_;
  WorkerId next_worker_ = 1;
  int total_threads_ = 0;
  uint64_t next_attempt_ = 1;
};

}  // namespace zc::farm
