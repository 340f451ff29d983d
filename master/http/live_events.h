// What the master tells its web interface (master/http) as it happens, and what the web
// interface may ask of the master. Plain data and callbacks: the HTTP code never reaches into
// the master's tables.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/net/asio.h"
#include "proto/zerocast.pb.h"

namespace zc::master::http {

struct FrameFinished {
  uint64_t job_id = 0;
  uint32_t width = 0, height = 0;
  double seconds = 0;                // from submit to the last tile
  uint32_t tiles = 0;                // tiles rendered by workers (not background)
  std::vector<std::string> workers;  // the workers that rendered at least one of them
};

struct TilePlaced {
  uint64_t job_id = 0;
  uint32_t x = 0, y = 0, width = 0, height = 0;
  std::string worker;
  std::vector<uint8_t> rgb;  // 8-bit RGB, rows top to bottom (the job's UINT8 pixels)
};

// Where the master sends the progress of a job the web interface submitted; called on the
// master's strand.
struct WebJobSink {
  std::function<void(TilePlaced)> tile;
  // The finished frame: its summary and all its pixels (8-bit RGB, background tiles too).
  std::function<void(FrameFinished, std::vector<uint8_t>)> finished;
  std::function<void(std::string)> failed;
};

// Implemented by the web interface; the master calls it on its own strand for every job.
class LiveObserver {
 public:
  virtual ~LiveObserver() = default;
  virtual void OnFrameFinished(const FrameFinished& frame) = 0;
  // A worker's result for a job that had already ended (cancelled, or finished by others'
  // results): rendered for nothing.
  virtual void OnTileAfterJobEnded(const std::string& worker) = 0;
};

// The master as the web interface sees it. Every function runs on `executor` (the master's
// strand) and nowhere else.
struct MasterAccess {
  net::asio::any_io_executor executor;
  std::function<nlohmann::json(proto::ListWhat)> listing;  // what `zerocast ... --json` prints
  // Queues a validated job; its id. Throws zc::Error with the master's reason for a refusal.
  std::function<uint64_t(const proto::JobSubmit&, WebJobSink)> submit;
  std::function<void(uint64_t)> cancel;  // a job the web interface submitted; gone: nothing
};

}  // namespace zc::master::http
