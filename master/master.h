// zerocast-master: serves the .zcv files of a directory and a dynamic tile pool (docs/design.md
// §6).
//
// A thin router over named parts: it accepts connections and runs the handshake
// (net::AcceptPeer), then routes each message to the part it concerns —
//   PeerRegistry   who is connected (peer_registry.h)
//   VolumeLibrary  the volumes served, and their chunks for workers (volume_library.h)
//   JobTable       jobs from submit to finished frame (job_table.h, frame_bands.h)
//   Dispatcher     tiles to workers over farm::TileScheduler (dispatcher.h)
//   listings       what `zerocast workers|jobs|volumes` show (listings.h)
//
// Threading: every connection reads, parses and writes on a strand of its own, so with
// io_threads > 1 the system calls and parsing run in parallel; all the state below lives on
// one strand (executor()), where each message is handled in turn.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>

#include "common/farm/tile_scheduler.h"
#include "common/net/address.h"
#include "common/net/asio.h"
#include "common/net/handshake.h"
#include "common/net/session.h"
#include "master/dispatcher.h"
#include "master/http/live_events.h"
#include "master/job_table.h"
#include "master/listings.h"
#include "master/peer_registry.h"
#include "master/volume_library.h"

namespace zc::master {

namespace asio = net::asio;
using net::error_code;
using net::tcp;

struct MasterOptions {
  net::HostPort listen;
  std::string volumes_dir;
  std::string token;  // empty: no authentication (only allowed on loopback)
  std::chrono::milliseconds dead_after{10000};
  std::chrono::milliseconds min_lease{10000};  // tile lease: max(this, 20× mean tile time)
  int credits_per_thread = 8;                  // tiles in flight per worker thread
  int refill_batch = 0;  // a busy worker is refilled this many at a time; 0 = half its window
  int tail_credits = 1;  // near the end of the pools, tiles per thread a worker may hold; 0 = off
  bool steal = false;    // end of frame: take queued tiles from deeper queues (revoking them)
  uint32_t chunk_bytes = 1u << 20;
  int io_threads = 1;  // threads running the io_context (the caller runs them; recorded here)
};

class Master {
 public:
  Master(asio::io_context& io, MasterOptions options);
  ~Master();
  // Binds and starts accepting; throws zc::Error when the address cannot be used.
  void Start();
  tcp::endpoint endpoint() const;
  // The strand the master's state lives on: call Stop (and nothing else) on it.
  asio::any_io_executor executor() const;
  void Stop();

  // The web interface's view (master/http/live_events.h); call these on executor().
  http::MasterAccess Access();
  void SetObserver(http::LiveObserver* observer) { observer_ = observer; }

 private:
  nlohmann::json Listing(proto::ListWhat what);  // as `zerocast workers|jobs|volumes --json`
  nlohmann::json Listing(const proto::ListRequest& request);
  // Validates and queues a job (client null: the web interface's); null with the refusal.
  Job* Enqueue(Peer* client, const proto::JobSubmit& request, proto::Envelope* refusal);
  void Launch(Job& job);
  asio::awaitable<void> AcceptLoop();
  asio::awaitable<void> Admit(tcp::socket socket);  // handshake, then registration
  void Register(std::shared_ptr<tcp::socket> socket, const net::PeerIdentity& identity,
                const std::string& address);
  void OnMessage(net::Session& session, proto::Envelope message);
  void OnWorkerMessage(Peer& worker, const proto::Envelope& message);
  void OnClientMessage(Peer& client, const proto::Envelope& message);
  void OnClose(net::Session& session);
  void Refuse(Peer& peer, proto::ErrorCode code, const std::string& message);

  void OnSubmit(Peer& client, const proto::JobSubmit& request);
  void OnCancel(Peer& client, uint64_t id);
  void OnList(Peer& client, const proto::ListRequest& request);
  void OnVolumeRequest(Peer& worker, const proto::VolumeRequest& request);
  void OnTileResults(Peer& worker, std::span<const proto::TileResult* const> results);
  enum class ResultEffect { kNone, kFinishedJob, kClosed };
  ResultEffect OnTileResult(Peer& worker, const proto::TileResult& result);
  void OnWorkerError(Peer& worker, const proto::Error& error);

  void Finish(Job& job);
  void FailJob(uint64_t id, proto::ErrorCode code, const std::string& message);
  void EndJob(uint64_t id);
  void Dispatch(WorkerId only = 0);
  void TimedDispatch();  // Dispatch, counted in the strand's serial time
  void CheckHeartbeats();

  asio::io_context& io_;
  asio::strand<asio::io_context::executor_type> strand_;
  MasterOptions options_;
  farm::TileScheduler scheduler_;
  PeerRegistry peers_;
  VolumeLibrary library_;
  JobTable jobs_;
  Dispatcher dispatcher_;
  tcp::acceptor acceptor_;
  asio::steady_timer heartbeat_timer_;
  MasterCounters counters_;
  net::AcceptOptions accept_options_;
  bool stopping_ = false;
  http::LiveObserver* observer_ = nullptr;
  std::map<uint64_t, http::WebJobSink> web_jobs_;
};

}  // namespace zc::master
