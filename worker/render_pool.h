// A worker's render threads (docs/design.md §6): tiles queue here once their job's scene is ready;
// each thread renders them through tile workers of its own (which keep the decoded cells of
// recent volumes across jobs) and hands each result to the outbox.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "common/render/ray_caster.h"
#include "common/render/volume_source.h"
#include "proto/zerocast.pb.h"
#include "worker/outbox.h"

namespace zc::worker {

using Clock = std::chrono::steady_clock;

// One job as the render threads see it: what its tiles sample and how their results travel.
struct JobRender {
  uint64_t id = 0;         // the master's job id (a restarted master counts from 1 again)
  uint64_t serial = 0;     // this worker's own, never reused: what render threads key on
  std::string volume_sha;  // named by the job's first tile on this connection (protocol 6)
  proto::PixelFormat pixel_format = proto::PIXEL_FORMAT_FLOAT32;  // how its results travel
  const render::VolumeSource* source = nullptr;                   // what its tiles sample
  std::shared_ptr<const void> keep;  // owns `source` (a volume or a partition)
  std::unique_ptr<render::Scene> scene;
  Clock::time_point arrived = Clock::now();  // its first tile reached this worker
  double setup_seconds = 0;                  // arrival → scene ready (volume fetch included)
  std::atomic<bool> setup_reported{false};   // the first result carries setup_seconds
};

struct RenderTask {
  std::shared_ptr<JobRender> job;
  uint32_t tile = 0;
  uint64_t attempt = 0;
  render::TileRect rect;
  uint64_t generation = 0;  // connection the task belongs to
};

class RenderPool {
 public:
  using ReportError =
      std::function<void(uint64_t job, proto::ErrorCode code, const std::string& message)>;
  // `report` is called from a render thread when a job cannot be rendered here.
  RenderPool(int threads, Outbox& outbox, ReportError report);
  ~RenderPool();  // Stop()

  void Start();
  void Stop();  // ends the threads once their tiles are done; joins them
  void Enqueue(RenderTask task);
  // Drops the queued tiles of these attempts (another worker took them, or their job ended);
  // a tile a thread has started is finished. Returns how many were dropped.
  size_t Revoke(const std::set<uint64_t>& attempts);
  void Clear();  // the connection is gone: its queued tiles go
  bool QueueLow() const { return queued_.load() < static_cast<size_t>(threads_); }

 private:
  void RenderLoop();

  int threads_;
  Outbox& outbox_;
  ReportError report_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<RenderTask> tasks_;
  std::atomic<size_t> queued_{0};  // tasks waiting for a render thread
  std::vector<std::thread> pool_;
  bool stop_ = false;
};

}  // namespace zc::worker
