// The master's jobs (docs/design.md §6): one frame each, from a client's submit to its last tile. A
// job holds its request, its tiles, the frame as results fill it, and what each worker spent on it;
// the table keeps the jobs in FIFO order and the buffers of frames already sent, for reuse.
//
//   Job& job = table.Add(client, request, volume, {}, {}, background);   // background filled
//   if (job.Fits(result)) ... ;                                          // else refuse it
//   if (scheduler accepted it && job.Place(worker, result)) finished: send job.Summary(...)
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
  Clock::time_point started = Clock::now(), last_progress{};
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
};

class JobTable {
 public:
  // A new job of `client` for `volume`. Its tiles whose rays all miss the volume (the
  // renderer's own test, flagged in `background` for the scheduler) are filled at once with
  // the pixel a worker would send for them; the rest wait for results.
  Job& Add(Peer* client, const proto::JobSubmit& request, const VolumeEntry& volume,
           std::vector<WorkerId> members, std::vector<proto::PeerAddress> cell_servers,
           std::vector<uint8_t>& background);
  Job* Find(uint64_t id);
  void Remove(uint64_t id);
  const std::deque<std::unique_ptr<Job>>& jobs() const { return jobs_; }
  std::vector<uint64_t> JobsOf(const Peer* client) const;
  std::vector<uint64_t> JobsServedBy(WorkerId member) const;  // redistribute jobs it is part of
  // A sent frame's buffer, kept for the next job of its size.
  void Recycle(std::vector<uint8_t> pixels);

 private:
  std::deque<std::unique_ptr<Job>> jobs_;  // FIFO
  uint64_t next_id_ = 1;
  std::vector<std::vector<uint8_t>> spare_pixels_;
};

}  // namespace zc::master
