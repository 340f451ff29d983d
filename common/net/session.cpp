#include "common/net/session.h"

#include <cstdio>
#include <exception>

#include "common/net/address.h"
#include "common/util/check.h"
#include "common/util/log.h"
#include "common/util/strings.h"

namespace zc::net {

std::shared_ptr<Session> Session::Create(tcp::socket socket, SessionOptions options) {
  return std::shared_ptr<Session>(new Session(std::move(socket), std::move(options)));
}

Session::Session(tcp::socket socket, SessionOptions options)
    : socket_(std::move(socket)),
      executor_(socket_.get_executor()),
      options_(std::move(options)),
      max_frame_(options_.max_frame),
      write_signal_(executor_),
      read_deadline_(executor_),
      close_deadline_(executor_) {
  ZC_CHECK(options_.max_frame <= kMaxFrameLimit);
  error_code ec;
  const tcp::endpoint remote = socket_.remote_endpoint(ec);
  peer_ = ec ? std::string("unconnected peer") : FormatEndpoint(remote);
  // Frames are small and latency-bound (tile leases); the writer batches, so Nagle only delays.
  socket_.set_option(tcp::no_delay(true), ec);
}

Session::~Session() = default;

void Session::Start(MessageHandler on_message, CloseHandler on_close) {
  ZC_CHECK(!started_);
  started_ = true;
  on_message_ = std::move(on_message);
  on_close_ = std::move(on_close);
  last_receive_ = std::chrono::steady_clock::now();
  auto self = shared_from_this();
  // The coroutines catch what they expect; anything else still closes the session, logged.
  auto on_escape = [self](std::exception_ptr escaped) {
    if (!escaped) return;
    try {
      std::rethrow_exception(escaped);
    } catch (const std::exception& e) {
      self->Stop(std::string("internal error: ") + e.what(), true);
    } catch (...) {
      self->Stop("internal error: unknown exception", true);
    }
  };
  asio::co_spawn(
      executor_, [self] { return self->Reader(); }, on_escape);
  asio::co_spawn(
      executor_, [self] { return self->Writer(); }, on_escape);
  if (options_.read_timeout.count() > 0) {
    asio::co_spawn(
        executor_, [self] { return self->Watchdog(); }, on_escape);
  }
}

bool Session::Deliver(const proto::Envelope& message) {
  FrameBytes frame = EncodeFrame(message, max_frame_.load());
  bool wake = false;
  {
    std::lock_guard lock(mutex_);
    if (!accepting_) return false;
    if (pending_frames_ > 0 && (pending_frames_ + 1 > options_.max_queued_frames ||
                                pending_bytes_ + frame.size() > options_.max_queued_bytes)) {
      return false;
    }
    ++pending_frames_;
    pending_bytes_ += frame.size();
    queue_.push_back(std::move(frame));
    wake = std::exchange(writer_waiting_, false);
  }
  if (wake) asio::post(executor_, [self = shared_from_this()] { self->write_signal_.cancel(); });
  return true;
}

void Session::Close() {
  {
    std::lock_guard lock(mutex_);
    accepting_ = false;
  }
  asio::post(executor_, [self = shared_from_this()] { self->BeginClose(); });
}

void Session::Abort(std::string reason) {
  {
    std::lock_guard lock(mutex_);
    accepting_ = false;
  }
  asio::post(executor_, [self = shared_from_this(), reason = std::move(reason)] {
    self->Stop(reason, false);
  });
}

void Session::set_max_frame(uint32_t max_frame) {
  ZC_CHECK(max_frame <= kMaxFrameLimit);
  max_frame_.store(max_frame);
}

bool Session::accepting() const {
  std::lock_guard lock(mutex_);
  return accepting_;
}

size_t Session::queued_frames() const {
  std::lock_guard lock(mutex_);
  return pending_frames_;
}

asio::awaitable<void> Session::Reader() {
  try {
    while (!stopped_) {
      proto::Envelope message = co_await reader_.Read(socket_, max_frame_);
      last_receive_ = std::chrono::steady_clock::now();
      // After Close or Abort (even before they reach the executor) messages are dropped.
      if (stopped_ || closing_ || !on_message_ || !accepting()) continue;
      try {
        on_message_(*this, std::move(message));
      } catch (const std::exception& e) {
        Stop(std::string("message handler failed: ") + e.what(), true);
      }
    }
  } catch (const ProtocolError& e) {
    // While closing, the peer hanging up is the end we wait for.
    if (closing_) {
      Stop("closed locally", false);
    } else {
      Stop(e.what(), true);
    }
  }
}

asio::awaitable<void> Session::Writer() {
  std::vector<FrameBytes> batch;
  std::vector<asio::const_buffer> buffers;
  while (!stopped_) {
    size_t batch_bytes = 0;
    {
      std::lock_guard lock(mutex_);
      while (!queue_.empty()) {
        batch_bytes += queue_.front().size();
        batch.push_back(std::move(queue_.front()));
        queue_.pop_front();
      }
      if (batch.empty() && !closing_) writer_waiting_ = true;
    }
    if (batch.empty()) {
      if (closing_) {
        // Everything is sent: half-close and let the reader wait for the peer's EOF.
        error_code ignored;
        socket_.shutdown(tcp::socket::shutdown_send, ignored);
        co_return;
      }
      write_signal_.expires_at(asio::steady_timer::time_point::max());
      error_code ec;
      co_await write_signal_.async_wait(asio::redirect_error(asio::use_awaitable, ec));
      continue;
    }
    buffers.clear();
    for (const auto& frame : batch) buffers.push_back(asio::buffer(frame));
    error_code ec;
    co_await asio::async_write(socket_, buffers, asio::redirect_error(asio::use_awaitable, ec));
    const size_t batch_frames = batch.size();
    batch.clear();
    if (stopped_) co_return;
    if (ec) {
      Stop("connection failed while writing: " + ec.message(), !closing_);
      co_return;
    }
    std::lock_guard lock(mutex_);
    pending_frames_ -= batch_frames;
    pending_bytes_ -= batch_bytes;
  }
}

asio::awaitable<void> Session::Watchdog() {
  const auto timeout = options_.read_timeout;
  while (!stopped_) {
    read_deadline_.expires_at(last_receive_ + timeout);
    error_code ec;
    co_await read_deadline_.async_wait(asio::redirect_error(asio::use_awaitable, ec));
    if (stopped_) co_return;
    if (std::chrono::steady_clock::now() >= last_receive_ + timeout) {
      Stop("no message received for " + std::to_string(timeout.count()) + " ms", true);
      co_return;
    }
  }
}

void Session::BeginClose() {
  if (stopped_ || closing_) return;
  closing_ = true;
  if (!started_) {
    Stop("closed locally", false);
    return;
  }
  close_deadline_.expires_after(options_.close_timeout);
  close_deadline_.async_wait([self = shared_from_this()](const error_code& ec) {
    if (!ec) self->Stop("closed locally (close timed out; queued messages may be lost)", false);
  });
  write_signal_.cancel();
}

void Session::Stop(const std::string& reason, bool peer_failure) {
  if (stopped_) return;
  stopped_ = true;
  {
    std::lock_guard lock(mutex_);
    accepting_ = false;
    writer_waiting_ = false;
    queue_.clear();
    pending_frames_ = 0;
    pending_bytes_ = 0;
  }
  error_code ignored;
  socket_.shutdown(tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
  write_signal_.cancel();
  read_deadline_.cancel();
  close_deadline_.cancel();
  if (peer_failure && options_.log_peer_failures) {
    log::Logger().log(
        EndsWith(reason, "by peer between frames") ? spdlog::level::debug : spdlog::level::warn,
        "connection {} closed: {}", peer_, reason);
  }
  // Dropping the callbacks breaks any cycle through a shared_ptr they hold.
  MessageHandler on_message = std::move(on_message_);
  on_message_ = nullptr;
  CloseHandler on_close = std::move(on_close_);
  on_close_ = nullptr;
  if (on_close) on_close(*this, reason);
}

}  // namespace zc::net
