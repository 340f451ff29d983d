// zerocast-worker: connects to a master, keeps the volumes it is asked for in a local
// content-addressed cache, renders the tiles it pulls on N threads and streams the pixels back
// (DESIGN §6). The volume stays compressed in memory.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "common/net/address.h"
#include "common/net/asio.h"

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
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace zc::worker
