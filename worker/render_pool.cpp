#include "worker/render_pool.h"

#include "common/render/render_thread.h"

#include <algorithm>
#include <map>
#include <utility>

#include "common/farm/job_spec.h"
#include "common/redist/partitioned_source.h"
#include "common/util/check.h"

namespace zc::worker {

RenderPool::RenderPool(int threads, Outbox& outbox, ReportError report)
    : threads_(threads), outbox_(outbox), report_(std::move(report)) {
  ZC_CHECK(threads_ > 0);
}

RenderPool::~RenderPool() {
  Stop();
}

void RenderPool::Start() {
  for (int t = 0; t < threads_; ++t) pool_.emplace_back([this] { RenderLoop(); });
}

void RenderPool::Stop() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : pool_) t.join();
  pool_.clear();
}

void RenderPool::Enqueue(RenderTask task) {
  {
    std::lock_guard lock(mutex_);
    tasks_.push_back(std::move(task));
    queued_ = tasks_.size();
  }
  wake_.notify_one();
}

size_t RenderPool::Revoke(const std::set<uint64_t>& attempts) {
  std::lock_guard lock(mutex_);
  const size_t before = tasks_.size();
  std::erase_if(tasks_, [&](const RenderTask& t) { return attempts.count(t.attempt) != 0; });
  queued_ = tasks_.size();
  return before - tasks_.size();
}

void RenderPool::Clear() {
  std::lock_guard lock(mutex_);
  tasks_.clear();
  queued_ = 0;
}

// One thread's life: take a tile, render it, hand the result over. (One function: the
// per-thread render state and the time accounting below belong together.)
void RenderPool::RenderLoop() {
  // Decoded cells per volume, kept across jobs (a new camera does not empty the cache), and
  // the tile workers of recent jobs, which borrow them.
  render::RenderThread state;
  std::vector<float> pixels;
  // Where this thread's time goes, reported with each result: waiting for work (counted from
  // the job's arrival at the earliest), rendering, and everything else (set-up of a tile
  // worker, packing and handing over the result; a hand-over's cost goes with the next one).
  auto wait_start = Clock::now();
  double carried_send = 0;
  const auto seconds = [](Clock::duration d) { return std::chrono::duration<double>(d).count(); };
  while (true) {
    RenderTask t;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || !tasks_.empty(); });
      if (stop_) return;
      t = std::move(tasks_.front());
      tasks_.pop_front();
      queued_ = tasks_.size();
    }
    // The queue runs low: results held back for a batch go now, so the master knows how few
    // tiles this worker still has (it refills sooner, and takes no tile a thread is on).
    if (QueueLow()) outbox_.FlushSoon();
    const auto got = Clock::now();
    const auto idle_from = std::max(wait_start, t.job->arrived);
    const double idle = got > idle_from ? seconds(got - idle_from) : 0.0;

    // The job keeps its Scene alive as long as its tile worker exists (tile workers are keyed
    // by Scene::id(), unique in the process, so a restarted master's job 1 is another scene),
    // the volume (or partition) its cells.
    state.Cells(*t.job->source, t.job->scene->request().cell_cache_bytes, t.job->keep);
    render::TileWorker* w = &state.Worker(*t.job->scene, t.job);
    auto* fetching = dynamic_cast<redist::PartitionedThread*>(&w->cells());
    const int ch = t.job->scene->channels();
    pixels.resize(static_cast<size_t>(t.rect.width()) * t.rect.height() * ch);
    const auto t0 = Clock::now();
    try {
      w->RenderTile(t.rect, pixels.data());
    } catch (const std::exception& e) {  // a peer that cannot deliver a cell
      state.Release(*t.job->scene);
      report_(t.job->id, proto::ERROR_UNAVAILABLE, e.what());
      wait_start = Clock::now();
      continue;
    }
    const auto t1 = Clock::now();
    const double busy = seconds(t1 - t0);
    const render::TileCounters c = w->TakeCounters();
    proto::TileResult result;
    auto* r = &result;
    r->set_job_id(t.job->id);
    r->set_tile_index(t.tile);
    r->set_attempt(t.attempt);
    farm::EncodePixels(pixels, t.job->pixel_format, *r->mutable_pixels());
    r->set_samples(c.samples);
    r->set_samples_skipped(c.samples_skipped);
    r->set_cells_decoded(c.cells_decoded);
    r->set_cache_hits(c.cache_hits);
    r->set_rays_terminated(c.rays_terminated);
    if (fetching) {
      const redist::FetchCounters f = fetching->TakeFetchCounters();
      r->set_cells_fetched(f.cells);
      r->set_fetch_bytes(f.bytes);
      r->set_fetch_seconds(f.seconds);
    }
    r->set_busy_seconds(busy);
    r->set_idle_seconds(idle);
    if (!t.job->setup_reported.exchange(true)) r->set_setup_seconds(t.job->setup_seconds);
    r->set_send_seconds(carried_send + seconds(t0 - got) + seconds(Clock::now() - t1));
    const auto post_start = Clock::now();
    outbox_.HandOver(std::move(result), t.generation, QueueLow());
    wait_start = Clock::now();
    carried_send = seconds(wait_start - post_start);
  }
}

}  // namespace zc::worker
