#include "common/farm/tile_scheduler.h"

#include <algorithm>
#include <stdexcept>

namespace zc::farm {

TileScheduler::TileScheduler(SchedulerOptions options) : options_(options) {}

TileScheduler::WorkerId TileScheduler::AddWorker(int threads) {
  const WorkerId id = next_worker_++;
  Worker& w = workers_[id];
  w.threads = std::max(1, threads);
  w.stats.threads = w.threads;
  w.credit = std::max(1, options_.credits_per_thread) * w.threads;
  w.refill = options_.refill_batch > 0 ? std::min(options_.refill_batch, w.credit)
                                       : std::max(1, w.credit / 2);
  w.stats.refill = w.refill;
  total_threads_ += w.threads;
  hungry_.insert(id);
  return id;
}

void TileScheduler::Requeue(JobId job_id, uint32_t tile) {
  auto jt = jobs_.find(job_id);
  if (jt == jobs_.end()) return;
  Job& job = jt->second;
  if (job.out[tile] > 0) --job.out[tile];
  if (job.done[tile] || job.out[tile] > 0) return;  // done, or a duplicate is still out
  job.pending.push_front(tile);
  ++job.stats.requeued;
}

size_t TileScheduler::RemoveWorker(WorkerId id) {
  auto it = workers_.find(id);
  if (it == workers_.end()) return 0;
  size_t returned = 0;
  for (const auto& [key, lease] : it->second.held) {
    auto jt = jobs_.find(key.first);
    if (jt != jobs_.end()) {
      jt->second.attempts.erase(lease.second);
      if (!jt->second.done[key.second]) ++returned;
    }
    Requeue(key.first, key.second);
  }
  total_threads_ -= it->second.threads;
  workers_.erase(it);
  hungry_.erase(id);
  return returned;
}

void TileScheduler::AddJob(JobId id, uint32_t tiles, const std::vector<uint8_t>* done,
                           const std::vector<uint32_t>* order) {
  if (order) {
    std::vector<uint8_t> seen(tiles, 0);
    for (uint32_t t : *order)
      if (order->size() != tiles || t >= tiles || seen[t]++)
        throw std::invalid_argument("AddJob: order is not a permutation of the tiles");
  }
  Job& job = jobs_[id];
  job.tiles = tiles;
  job.done.assign(tiles, 0);
  job.out.assign(tiles, 0);
  job.stats.tiles = tiles;
  for (uint32_t i = 0; i < tiles; ++i) {
    const uint32_t t = order ? (*order)[i] : i;
    if (done && t < done->size() && (*done)[t]) {
      job.done[t] = 1;
      ++job.stats.done;
    } else {
      job.pending.push_back(t);
    }
  }
}

void TileScheduler::RemoveJob(JobId id) {
  if (jobs_.erase(id) == 0) return;
  for (auto& [wid, w] : workers_) {  // its tiles no longer hold credit, and need not be rendered
    for (auto it = w.held.lower_bound({id, 0}); it != w.held.end() && it->first.first == id;) {
      revocations_.push_back({wid, id, it->first.second, it->second.second});
      it = w.held.erase(it);
      if (w.credit++ == 0) hungry_.insert(wid);
    }
    w.stats.in_flight = w.held.size();
  }
}

bool TileScheduler::Finished(JobId id) const {
  auto it = jobs_.find(id);
  return it != jobs_.end() && it->second.stats.done == it->second.tiles;
}

TileScheduler::JobStats TileScheduler::JobStatsOf(JobId id) const {
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return {};
  JobStats s = it->second.stats;
  s.pending = static_cast<uint32_t>(it->second.pending.size());
  return s;
}

TileScheduler::WorkerStats TileScheduler::WorkerStatsOf(WorkerId id) const {
  auto it = workers_.find(id);
  return it == workers_.end() ? WorkerStats{} : it->second.stats;
}

// The next tile for worker `w`: the oldest job's next pending tile; with nothing pending
// anywhere, a tile taken from the worker with the deepest queue (steal_queued), else a tile
// another worker holds alone (end of frame).
bool TileScheduler::Next(WorkerId id, Worker& w, Assignment& a, WorkerId& victim,
                         size_t steal_until) {
  victim = 0;
  for (auto& [job_id, job] : jobs_) {
    while (!job.pending.empty() && job.done[job.pending.front()]) job.pending.pop_front();
    if (job.pending.empty()) continue;
    a = {id, job_id, job.pending.front(), 0, false};
    job.pending.pop_front();
    return true;
  }
  if (!options_.end_of_frame_duplicates) return false;
  if (options_.steal_queued && w.held.size() < steal_until) {
    // Only from a worker that holds at least two tiles more, so moving one evens the queues
    // and tiles never bounce between equally loaded workers; its newest hand-out, the tile
    // likeliest to wait at the back of its queue.
    Worker* from = nullptr;
    WorkerId from_id = 0;
    for (auto& [vid, v] : workers_)
      if (vid != id && v.held.size() > w.held.size() + 1 &&
          (!from || v.held.size() > from->held.size())) {
        from = &v;
        from_id = vid;
      }
    if (from) {
      const std::pair<JobId, uint32_t>* best = nullptr;
      uint64_t best_attempt = 0;
      for (const auto& [key, lease] : from->held) {
        auto jt = jobs_.find(key.first);
        if (jt == jobs_.end() || jt->second.done[key.second] || jt->second.out[key.second] != 1)
          continue;
        if (lease.second > best_attempt) {
          best = &key;
          best_attempt = lease.second;
        }
      }
      if (best) {
        a = {id, best->first, best->second, best_attempt, false, true};
        victim = from_id;
        return true;
      }
    }
  }
  if (options_.steal_queued) {
    // Nothing to take: plain duplicates only for a worker about to run dry, two per thread.
    if (steal_until == 0 || w.held.size() >= 2 * static_cast<size_t>(w.threads)) return false;
  }
  for (auto& [job_id, job] : jobs_) {
    if (!job.stragglers_built) {
      for (uint32_t t = 0; t < job.tiles; ++t)
        if (!job.done[t] && job.out[t] == 1) job.stragglers.push_back(t);
      job.stragglers_built = true;
    }
    auto& s = job.stragglers;
    while (!s.empty() && (job.done[s.front()] || job.out[s.front()] != 1)) s.pop_front();
    for (auto it = s.begin(); it != s.end(); ++it) {
      if (job.done[*it] || job.out[*it] != 1 || w.held.count({job_id, *it})) continue;
      a = {id, job_id, *it, 0, true};
      s.erase(it);
      return true;
    }
  }
  return false;
}

void TileScheduler::Give(WorkerId id, Worker& w, JobId job_id, Job& job, uint32_t tile,
                         TimePoint now, bool duplicate, std::vector<Assignment>& out) {
  const uint64_t attempt = next_attempt_++;
  job.attempts[attempt] = {tile, id};
  ++job.out[tile];
  ++job.stats.issued;
  if (duplicate) ++job.stats.duplicates_issued;
  w.held[{job_id, tile}] = {now, attempt};
  w.stats.in_flight = w.held.size();
  --w.credit;
  out.push_back({id, job_id, tile, attempt, duplicate});
}

// The worker no longer holds the tile (its attempt stays valid: if it had started the tile,
// its result still counts when it comes first).
void TileScheduler::Revoke(WorkerId id, Worker& w, JobId job_id, uint32_t tile, uint64_t attempt) {
  w.held.erase({job_id, tile});
  w.stats.in_flight = w.held.size();
  if (w.credit++ == 0) hungry_.insert(id);
  revocations_.push_back({id, job_id, tile, attempt});
}

void TileScheduler::TakeRevocations(std::vector<Revocation>& out) {
  std::stable_sort(revocations_.begin(), revocations_.end(),
                   [](const Revocation& a, const Revocation& b) { return a.worker < b.worker; });
  out.insert(out.end(), revocations_.begin(), revocations_.end());
  revocations_.clear();
}

void TileScheduler::DispatchTo(WorkerId id, TimePoint now, std::vector<Assignment>& out) {
  auto it = workers_.find(id);
  if (it == workers_.end()) return;
  Worker& w = it->second;
  const size_t held = w.held.size();
  size_t cap = held + static_cast<size_t>(std::max(0, w.credit));  // the full window
  if (options_.tail_credits_per_thread > 0 && total_threads_ > 0) {
    size_t pending = 0;  // an upper bound: done tiles leave the pools lazily
    for (const auto& [job_id, job] : jobs_) pending += job.pending.size();
    const size_t threads = static_cast<size_t>(total_threads_);
    const size_t per_thread = std::max<size_t>(
        static_cast<size_t>(options_.tail_credits_per_thread), (pending + threads - 1) / threads);
    cap = std::min(cap, per_thread * static_cast<size_t>(w.threads));
  }
  if (held >= cap) return;  // keeps its credit; served again when a result comes back
  size_t room = cap - held;
  if (held > 0 && room < std::min<size_t>(static_cast<size_t>(w.refill), (cap + 1) / 2)) return;
  // A worker about to run dry (nothing queued behind the tiles its threads render) may take
  // tiles from deeper queues, up to two per thread, in one go: steals stay few and each one
  // feeds it for a while.
  const size_t threads = static_cast<size_t>(w.threads);
  const size_t steal_until = held <= threads ? 2 * threads : 0;
  Assignment a;
  WorkerId victim = 0;
  while (room > 0 && w.credit > 0 && Next(id, w, a, victim, steal_until)) {
    Job& job = jobs_[a.job];
    if (victim) {  // taken from its holder, who is told to drop it
      const uint64_t theirs = a.attempt;
      --job.out[a.tile];
      ++job.stats.stolen;
      Revoke(victim, workers_[victim], a.job, a.tile, theirs);
    }
    Give(id, w, a.job, job, a.tile, now, a.duplicate, out);
    if (victim) out.back().stolen = true;
    --room;
  }
  if (w.credit == 0) hungry_.erase(id);
}

void TileScheduler::Dispatch(TimePoint now, std::vector<Assignment>& out) {
  for (auto it = hungry_.begin(); it != hungry_.end();) {
    const WorkerId id = *it++;
    DispatchTo(id, now, out);
  }
}

TileScheduler::Outcome TileScheduler::Complete(WorkerId id, JobId job_id, uint32_t tile,
                                               uint64_t attempt, double busy_seconds) {
  auto wt = workers_.find(id);
  if (wt == workers_.end()) return Outcome::kFenced;
  Worker& w = wt->second;
  auto jt = jobs_.find(job_id);
  if (jt == jobs_.end()) return Outcome::kLate;
  Job& job = jt->second;
  auto at = job.attempts.find(attempt);
  if (at == job.attempts.end() || at->second != std::make_pair(tile, id)) return Outcome::kFenced;
  job.attempts.erase(at);
  w.stats.busy_seconds += busy_seconds;
  if (auto h = w.held.find({job_id, tile}); h != w.held.end() && h->second.second == attempt) {
    w.held.erase(h);
    w.stats.in_flight = w.held.size();
    if (w.credit++ == 0) hungry_.insert(id);
    if (job.out[tile] > 0) --job.out[tile];
  }  // else its lease had expired: the tile went back to the pool then
  if (job.done[tile]) {
    ++w.stats.tiles_late;
    return Outcome::kLate;
  }
  job.done[tile] = 1;
  ++job.stats.done;
  ++w.stats.tiles_done;
  return Outcome::kAccepted;
}

size_t TileScheduler::ExpireLeases(TimePoint now) {
  size_t requeued = 0;
  for (auto& [id, w] : workers_) {
    const double mean =
        w.stats.tiles_done ? w.stats.busy_seconds / static_cast<double>(w.stats.tiles_done) : 0.0;
    const auto lease = std::max<std::chrono::nanoseconds>(
        options_.min_lease, std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::duration<double>(options_.lease_multiple * mean)));
    for (auto it = w.held.begin(); it != w.held.end();) {
      if (now - it->second.first <= lease) {
        ++it;
        continue;
      }
      // The attempt stays valid: a late result is still welcome while the tile is not done.
      auto jt = jobs_.find(it->first.first);
      if (jt != jobs_.end() && !jt->second.done[it->first.second]) ++requeued;
      Requeue(it->first.first, it->first.second);
      it = w.held.erase(it);
      if (w.credit++ == 0) hungry_.insert(id);
    }
    w.stats.in_flight = w.held.size();
  }
  return requeued;
}

}  // namespace zc::farm
