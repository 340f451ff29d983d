// zerocast-master: serves the .zcv files of a directory and a dynamic tile pool (DESIGN §6).
// Runs on one io_context thread; all state below is touched only from that thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "common/net/address.h"
#include "common/net/asio.h"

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

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace zc::master
