#include "worker/outbox.h"

#include <cstdio>
#include <exception>

#include "common/util/log.h"

namespace zc::worker {
namespace {

// Results travel in messages far below the frame limit.
constexpr size_t kMaxBatchPixelBytes = size_t{4} << 20;

}  // namespace

Outbox::Outbox(net::asio::io_context& io) : io_(io) {}

void Outbox::Connect(std::shared_ptr<net::Session> session, uint64_t generation) {
  session_ = std::move(session);
  generation_ = generation;
}

void Outbox::Disconnect() {
  session_.reset();
}

void Outbox::HandOver(proto::TileResult result, uint64_t generation, bool queue_low) {
  bool wake = false;
  {
    std::lock_guard lock(mutex_);
    held_.emplace_back(std::move(result), generation);
    const bool due = held_.size() >= batch_.load() || queue_low;
    wake = due && !flush_posted_;
    flush_posted_ = flush_posted_ || wake;
  }
  if (wake) net::asio::post(io_, [this] { Flush(); });
}

void Outbox::FlushSoon() {
  bool wake = false;
  {
    std::lock_guard lock(mutex_);
    wake = !held_.empty() && !flush_posted_;
    flush_posted_ = flush_posted_ || wake;
  }
  if (wake) net::asio::post(io_, [this] { Flush(); });
}

void Outbox::Flush() {
  std::vector<std::pair<proto::TileResult, uint64_t>> ready;
  {
    std::lock_guard lock(mutex_);
    ready.swap(held_);
    flush_posted_ = false;
  }
  if (!session_) return;
  proto::Envelope e;
  auto* batch = e.mutable_tile_results();
  size_t bytes = 0;
  const auto send = [&] {
    try {
      session_->Deliver(e);
    } catch (const std::exception& error) {
      // A message the peer would refuse (the master validates tiles against this; a result
      // that still does not fit must not take the worker down): its tiles are re-issued
      // when their lease ends.
      log::Warn("could not send {} tile results: {}", batch->tiles_size(), error.what());
    }
    batch->clear_tiles();
    bytes = 0;
  };
  for (auto& [result, generation] : ready) {
    if (generation != generation_) continue;  // rendered for a connection that is gone
    // A batch never holds more than kMaxBatchPixelBytes besides its first tile, which fits a
    // message on its own (farm::kMaxTilePixelBytes).
    if (batch->tiles_size() > 0 && bytes + result.pixels().size() > kMaxBatchPixelBytes) send();
    bytes += result.pixels().size();
    *batch->add_tiles() = std::move(result);
  }
  if (batch->tiles_size() > 0) send();
}

}  // namespace zc::worker
