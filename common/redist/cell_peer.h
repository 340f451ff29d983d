// Worker-to-worker cell transfer for the redistribution baseline, over the farm's framing
// (4-byte length + Envelope) and its handshake (common/net/handshake.h, role ROLE_PEER, no
// hello).
//
//   CellServer server({"10.0.0.2", 0}, token);       // a worker's --peers address
//   server.Publish(sha, part, owned_cells);           // requests for that part wait until then
//   CellClient client(server_address, token, name);   // one per render thread and owner
//   client.Fetch(sha, part, keys, values_per_cell, out);
//
// Both ends use blocking sockets: a render thread that lacks a cell can do nothing else until
// it arrives, which is exactly the cost the baseline has. The handshake is the farm's own
// coroutine, run on the connection before it turns blocking (net::RunBlocking). The server runs
// one thread per connection (a farm has few peers: workers × render threads), at most
// CellServerLimits::max_connections of them (further connections wait in the listen backlog
// until one ends), and every connection has a deadline: the handshake one, then an idle one
// between requests, so a silent or stalled peer gives its thread back.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "common/net/address.h"
#include "common/redist/partition.h"
#include "common/util/check.h"
#include "proto/zerocast.pb.h"

namespace zc::redist {

struct CellServerLimits {
  size_t max_connections = 256;  // connections served at once, one thread each
  std::chrono::milliseconds handshake_timeout{10000};  // to prove the secret
  std::chrono::milliseconds idle_timeout{60000};       // between requests, and for a reply's send
};

class CellServer {
 public:
  // Binds and starts accepting. An empty token accepts any peer: only allowed on a loopback
  // address (as the master does). Throws zc::Error naming the address.
  CellServer(const net::HostPort& listen, std::string token, CellServerLimits limits = {});
  ~CellServer();  // Stop()
  CellServer(const CellServer&) = delete;
  CellServer& operator=(const CellServer&) = delete;

  net::HostPort address() const { return address_; }  // the port actually bound
  // Serves `cells` as part cells->part() of volume `sha`; replaces a previous one.
  void Publish(const std::string& sha, std::shared_ptr<const OwnedCells> cells);
  void Unpublish(const std::string& sha, Part part);
  // How long a request for a part not (yet) published waits before it is refused.
  void set_publish_wait(std::chrono::milliseconds wait) { publish_wait_ = wait; }
  uint64_t cells_served() const;
  size_t connections() const;  // being served now
  void Stop();

 private:
  using Key = std::tuple<std::string, uint32_t, uint32_t>;  // sha, index, count
  void AcceptLoop();
  void Serve(int fd);
  proto::Envelope Answer(const proto::Envelope& request);
  std::shared_ptr<const OwnedCells> Find(const Key& key);

  net::HostPort address_;
  std::string token_;
  CellServerLimits limits_;
  int listen_fd_ = -1;
  std::thread acceptor_;
  mutable std::mutex mutex_;
  std::condition_variable published_;
  std::condition_variable slot_freed_;  // a connection ended (its thread is about to return)
  std::map<Key, std::shared_ptr<const OwnedCells>> parts_;
  std::vector<int> connections_;  // open fds, one detached thread each; shut down by Stop()
  std::chrono::milliseconds publish_wait_{60000};
  uint64_t cells_served_ = 0;
  bool stopping_ = false;
};

// The server had closed the connection (e.g. as idle) before it answered: a fresh connection
// may succeed where this one failed.
class CellConnectionClosed : public Error {
 public:
  using Error::Error;
};

class CellClient {
 public:
  // Connects and authenticates (both ways); throws zc::Error naming the peer on failure. A reply
  // slower than `timeout` fails the fetch.
  CellClient(const net::HostPort& server, const std::string& token, const std::string& name,
             std::chrono::milliseconds timeout = std::chrono::milliseconds(90000));
  ~CellClient();
  CellClient(const CellClient&) = delete;
  CellClient& operator=(const CellClient&) = delete;

  // Fetches cells (key = block · 64 + cell) of part `part` into out[i · values_per_cell ...].
  // Returns the reply's size in bytes. Throws zc::Error naming the peer (CellConnectionClosed
  // when the connection had been closed or reset before the reply began).
  size_t Fetch(const std::string& sha, Part part, std::span<const uint64_t> keys,
               int values_per_cell, float* out);

 private:
  net::HostPort server_;
  int fd_ = -1;
};

}  // namespace zc::redist
