// A worker's results on their way to the master (the last stop of a tile's trip): render
// threads hand each TileResult over; the io thread sends them in batches of the size the
// master refills with (TileResults), or at once when the worker's queue of tiles runs low, so
// the master knows how few tiles it has and nobody waits for a batch to fill.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "common/net/asio.h"
#include "common/net/session.h"
#include "proto/zerocast.pb.h"

namespace zc::worker {

class Outbox {
 public:
  explicit Outbox(net::asio::io_context& io);

  // io thread: the connection results go to, and its generation; results rendered for another
  // connection are dropped.
  void Connect(std::shared_ptr<net::Session> session, uint64_t generation);
  void Disconnect();
  // The batch size the master asked for (any thread).
  void set_batch(uint32_t results) { batch_ = results; }

  // Render threads. `queue_low`: the worker holds fewer queued tiles than threads.
  void HandOver(proto::TileResult result, uint64_t generation, bool queue_low);
  // Sends what is held back soon (the queue of tiles ran low).
  void FlushSoon();

 private:
  void Flush();  // io thread

  net::asio::io_context& io_;
  std::shared_ptr<net::Session> session_;  // io thread
  uint64_t generation_ = 0;                // io thread
  std::mutex mutex_;
  std::vector<std::pair<proto::TileResult, uint64_t>> held_;  // result, connection generation
  bool flush_posted_ = false;
  std::atomic<uint32_t> batch_{1};
};

}  // namespace zc::worker
