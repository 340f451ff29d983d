// Who is connected to the master: every authenticated peer by its session, and the workers
// also by their id in the scheduler. What the master knows of a peer comes from its handshake
// (net::PeerIdentity) and from what it reports later (heartbeats, results).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "common/farm/tile_scheduler.h"
#include "common/net/handshake.h"
#include "common/net/session.h"
#include "master/log_limit.h"
#include "proto/zerocast.pb.h"

namespace zc::master {

using Clock = std::chrono::steady_clock;
using WorkerId = farm::TileScheduler::WorkerId;

struct Peer {
  std::shared_ptr<net::Session> session;
  proto::Role role = proto::ROLE_UNSPECIFIED;
  std::string name, host;
  std::string address;  // "ip:port" the connection comes from
  int threads = 1;
  WorkerId worker_id = 0;            // in the scheduler (workers only)
  std::set<uint64_t> jobs_sent;      // jobs whose request it has
  std::vector<uint64_t> jobs_ended;  // of those, ended: named in its next batch
  uint32_t jobs_held = 0;            // what its heartbeat says it keeps
  uint64_t volume_bytes_sent = 0;
  uint64_t pixel_bytes_received = 0;              // tile results' pixels, duplicates included
  uint64_t tiles_revoked = 0, tiles_dropped = 0;  // revocations sent; dropped (its heartbeat)
  double measured_speed = 0;  // samples/s of one thread, from the worker's hello
  double idle_seconds = 0, send_seconds = 0, setup_seconds = 0;  // reported by the worker
  proto::PeerAddress cell_server;  // its --peers address (port 0: none)
  Clock::time_point last_heard = Clock::now(), connected = Clock::now();
  LogLimit log_limit;  // the master's log lines this peer's messages cause
};

// The peer a handshake admitted, connecting from `address` ("ip:port"): named by its hello
// (else by its address), 1..1024 threads, and its cell server's address as others reach it.
std::unique_ptr<Peer> PeerFromHandshake(const net::PeerIdentity& identity,
                                        const std::string& address);

class PeerRegistry {
 public:
  Peer& Add(std::unique_ptr<Peer> peer);
  Peer* Find(const net::Session* session);
  // Forgets the peer (and the worker id it had); returns it, or null when it was not here.
  std::unique_ptr<Peer> Remove(const net::Session* session);

  // A worker joins the scheduler under `id`.
  void EnrolWorker(Peer& peer, WorkerId id);
  Peer* Worker(WorkerId id);
  const std::map<WorkerId, Peer*>& workers() const { return workers_; }

  // The peers silent for longer than `limit` at `now`.
  std::vector<Peer*> Silent(Clock::time_point now, Clock::duration limit) const;
  std::vector<Peer*> All() const;

 private:
  std::map<const net::Session*, std::unique_ptr<Peer>> peers_;
  std::map<WorkerId, Peer*> workers_;  // ready workers by scheduler id
};

}  // namespace zc::master
