// zerocast-worker: connects to a master, keeps the volumes it is asked for in a local
// content-addressed cache, renders the tiles it pulls on N threads and streams the pixels back
// (docs/design.md §6). The volume stays compressed in memory.
//
// A thin router over named parts. It connects (reconnecting with backoff), runs the handshake
// (net::JoinServer) and routes each message; a tile travels in one direction through
//   JobScenes   its job's request and scene; it waits there for the volume (job_scenes.h)
//   VolumeCache the volumes, fetched, verified and evicted (volume_cache.h)
//   Partitions  redistribute jobs: the part this worker serves, the peers' cells (partitions.h)
//   RenderPool  the render threads (render_pool.h)
//   Outbox      results, batched, onto the connection (outbox.h)
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "common/net/address.h"
#include "common/net/asio.h"
#include "common/net/session.h"
#include "common/redist/cell_peer.h"
#include "worker/job_scenes.h"
#include "worker/outbox.h"
#include "worker/partitions.h"
#include "worker/render_pool.h"
#include "worker/volume_cache.h"

namespace zc::worker {

namespace asio = net::asio;
using net::error_code;
using net::tcp;

struct WorkerOptions {
  net::HostPort master;
  std::string cache_dir;
  int threads = 0;  // 0 = hardware threads
  std::string token;
  std::string name;  // default: host name + pid
  std::chrono::milliseconds heartbeat{2000};
  uint64_t fetch_window = 8u << 20;           // bytes requested at a time
  uint64_t cache_limit = uint64_t{10} << 30;  // bytes of .zcv files kept; least recently used go
  // Redistribute jobs (--peers): where this worker's cell server listens; absent = it serves
  // no part (it can still render such jobs' tiles, fetching every cell).
  std::optional<net::HostPort> peers;
};

class Worker {
 public:
  explicit Worker(WorkerOptions options);
  ~Worker();
  // Runs until Stop() (or a refused token): connects, reconnects with backoff, renders.
  // Returns the process exit status.
  int Run();
  void Stop();  // thread-safe

 private:
  asio::awaitable<void> ConnectLoop();
  // One connection, from the handshake until it closes. Throws when the master cannot be
  // reached or the handshake breaks off.
  enum class Connection { kUnreachable, kRefused, kClosed };
  asio::awaitable<Connection> Serve(tcp::socket socket);
  void OnMessage(const proto::Envelope& message);
  void OnRevoke(const proto::TileRevoke& revoke);
  void OnVolumeReady(const std::string& sha);
  void Forget();  // the connection's work: the master re-issues the tiles of a lost worker
  void Deliver(const proto::Envelope& message);  // on the connection, if there is one
  // From any thread: tells the master a job cannot be rendered here (it fails the job).
  void ReportJobError(uint64_t job, proto::ErrorCode code, const std::string& message);
  void Heartbeat();
  void Log(const std::string& line) const;

  WorkerOptions options_;
  asio::io_context io_;
  asio::steady_timer heartbeat_timer_, closed_signal_;
  asio::signal_set signals_{io_, SIGINT, SIGTERM};
  std::shared_ptr<net::Session> session_;
  uint64_t generation_ = 0;  // of the connection
  bool stopping_ = false;
  int exit_status_ = 0;
  double measured_speed_ = 0;   // samples per second of one render thread, measured at start
  uint64_t tiles_dropped_ = 0;  // revoked before a thread took them

  std::unique_ptr<redist::CellServer> cell_server_;
  VolumeCache cache_;
  Outbox outbox_;
  RenderPool pool_;
  Partitions partitions_;
  JobScenes scenes_;
};

}  // namespace zc::worker
