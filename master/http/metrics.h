// /metrics (docs/live.md): the farm in the Prometheus text exposition format, version 0.0.4.
// Per-worker counters come from the `zerocast workers --json` listing (the one source of
// those figures); frames, the frame-time histogram and the tiles rendered for ended jobs from
// the master's events.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "master/http/live_events.h"

namespace zc::master::http {

class FrameStats {
 public:
  static constexpr std::array<double, 12> kBucketSeconds = {0.01, 0.025, 0.05, 0.1, 0.25, 0.5,
                                                            1,    2.5,   5,    10,  30,   60};
  void Add(const FrameFinished& frame);
  void AddTileAfterJobEnded(const std::string& worker) { ++tiles_after_job_ended_[worker]; }

  uint64_t frames() const { return frames_; }
  double seconds_sum() const { return seconds_sum_; }
  // Frames with seconds ≤ kBucketSeconds[i] (cumulative, as Prometheus wants).
  const std::array<uint64_t, kBucketSeconds.size()>& buckets() const { return buckets_; }
  const std::map<std::string, uint64_t>& frames_by_worker() const { return frames_by_worker_; }
  const std::map<std::string, uint64_t>& tiles_after_job_ended() const {
    return tiles_after_job_ended_;
  }

 private:
  uint64_t frames_ = 0;
  double seconds_sum_ = 0;
  std::array<uint64_t, kBucketSeconds.size()> buckets_{};
  std::map<std::string, uint64_t> frames_by_worker_, tiles_after_job_ended_;
};

// `workers` and `jobs` are the listings' JSON (ListWorkers, ListJobs).
std::string PrometheusText(const nlohmann::json& workers, const nlohmann::json& jobs,
                           const FrameStats& frames);

}  // namespace zc::master::http
