// The master's jobs (docs/design.md §6): one frame each, from a client's submit to its last tile. A
// job holds its request, its tiles, the frame as results fill it, and what each worker spent on it;
// the table keeps the jobs in FIFO order, the buffers of frames already sent, for reuse, and a
// bounded history of the jobs that ended (what `zerocast jobs --all` and `job ID` show).
//
//   Job& job = table.Add(client, request, volume, {}, {}, background);   // background filled
//   if (job.Fits(result)) ... ;                                          // else refuse it
//   if (scheduler accepted it && job.Place(worker, result)) finished: send job.Summary(...)
//   table.End(job.id, JobState::kDone);                                  // into the history
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/farm/tile_scheduler.h"
#include "common/render/ray_caster.h"
#include "master/peer_registry.h"
#include "master/volume_library.h"
#include "proto/zerocast.pb.h"

namespace zc::master {

using WallClock = std::chrono::system_clock;

enum class JobState { kQueued, kRunning, kDone, kFailed, kCancelled };
// "queued", "running", "done", "failed", "cancelled" (the JSON's and the tables' word).
const char* JobStateName(JobState state);

// A job as people and programs follow it, without its pixels: what `zerocast jobs` lists and
// the JSON of one job (listings.h) is made of. A snapshot: it does not change once taken.
struct JobRecord {
  uint64_t id = 0;
  JobState state = JobState::kQueued;
  std::string submitter;  // the client's name (user@host)
  std::string volume;     // the volume's file name
  uint32_t width = 0, height = 0;
  uint32_t tiles_done = 0, tiles_total = 0, background_tiles = 0;
  WallClock::time_point submitted;
  std::optional<WallClock::time_point> started;  // its first tile went to a worker
  std::optional<WallClock::time_point> ended;
  double seconds = 0;        // submit to end (to the snapshot while it is active)
  double frame_seconds = 0;  // first tile out to end (to the snapshot while it runs)
  struct WorkerShare {
    std::string name;
    uint32_t tiles = 0;  // tiles of this job it delivered first
  };
  std::vector<WorkerShare> workers;  // every worker that sent a result for it, by name
  std::string message;               // why it failed, or who cancelled it
};

struct Job {
  uint64_t id = 0;
  Peer* client = nullptr;  // null once the client is gone
  proto::JobSubmit request;
  VolumeEntry volume;
  std::vector<render::TileRect> tiles;
  int channels = 3;
  size_t pixel_bytes = 3 * sizeof(float);  // channels × bytes per sample of its pixel_format
  std::vector<uint8_t> pixels;             // the frame as it travels (rows top to bottom)
  uint32_t tiles_done = 0, background_tiles = 0;
  struct PerWorker {
    uint32_t tiles = 0;
    double busy = 0, idle = 0, send = 0, setup = 0;
  };
  std::map<std::string, PerWorker> per_worker;
  proto::FrameResult totals;
  Clock::time_point started = Clock::now(), last_progress{};  // started: its submit
  WallClock::time_point submitted = WallClock::now();         // the same instant
  std::optional<Clock::time_point> first_dispatch;            // its first tile out
  std::string submitter;
  // Redistribute jobs: the workers that each serve one part of the volume, in part order,
  // and their cell servers. Any worker may render the job's tiles; a member that leaves
  // takes its part with it and fails the job.
  std::vector<WorkerId> members;
  std::vector<proto::PeerAddress> cell_servers;

  bool finished() const { return tiles_done == tiles.size(); }
  // False when a result for one of its tiles has the wrong number of pixel bytes (it must
  // never mark the tile done).
  bool Fits(const proto::TileResult& result) const;
  // The worker's reported times, whether or not the result is used.
  void CountTime(const std::string& worker, const proto::TileResult& result);
  // An accepted result: its pixels into the frame, its counters into the totals. Returns
  // finished().
  bool Place(const std::string& worker, const proto::TileResult& result);
  // The client's Progress message when one is due: at most every 100 ms, and at the end.
  std::optional<proto::Envelope> ProgressDue(Clock::time_point now, uint32_t workers);
  // Everything about the finished frame but its pixels.
  proto::FrameResult Summary(Clock::time_point now) const;
  // A worker's part of a redistribute job: its index among the members, or none (= count).
  proto::PartitionPlan PlanFor(WorkerId worker) const;
  // A tile of it goes to a worker at `now`: queued becomes running.
  void Dispatched(Clock::time_point now);
  // The job as it is at `now` (queued or running).
  JobRecord Record(Clock::time_point now) const;
};

class JobTable {
 public:
  static constexpr size_t kDefaultHistory = 1000;
  // Keeps the `history` most recent ended jobs (at least one).
  explicit JobTable(size_t history = kDefaultHistory);

  // A new job of `client` for `volume`. Its tiles whose rays all miss the volume (the
  // renderer's own test, flagged in `background` for the scheduler) are filled at once with
  // the pixel a worker would send for them; the rest wait for results.
  Job& Add(Peer* client, const proto::JobSubmit& request, const VolumeEntry& volume,
           std::vector<WorkerId> members, std::vector<proto::PeerAddress> cell_servers,
           std::vector<uint8_t>& background);
  Job* Find(uint64_t id);
  // The job leaves the table as `how` (done, failed or cancelled; `message` says why) and its
  // record goes into the history, where the oldest beyond the limit is forgotten. One log
  // line says so.
  void End(uint64_t id, JobState how, std::string message = {});
  // The active jobs in FIFO order and, with `ended`, the history after them, newest first.
  std::vector<JobRecord> Records(bool ended, Clock::time_point now) const;
  // One job, active or in the history; none when it is unknown or forgotten.
  std::optional<JobRecord> RecordOf(uint64_t id, Clock::time_point now) const;
  size_t history_limit() const { return history_limit_; }
  const std::deque<std::unique_ptr<Job>>& jobs() const { return jobs_; }
  std::vector<uint64_t> JobsOf(const Peer* client) const;
  std::vector<uint64_t> JobsServedBy(WorkerId member) const;  // redistribute jobs it is part of
  // A sent frame's buffer, kept for the next job of its size.
  void Recycle(std::vector<uint8_t> pixels);

 private:
  std::deque<std::unique_ptr<Job>> jobs_;  // FIFO
  std::deque<JobRecord> history_;          // ended jobs, newest first
  size_t history_limit_;
  uint64_t next_id_ = 1;
  std::vector<std::vector<uint8_t>> spare_pixels_;
};

}  // namespace zc::master
