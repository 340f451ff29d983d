// One framed connection: a shared_ptr session with one reader and one writer coroutine and a
// bounded write queue (the structure of Asio 1.18's chat server example).
//
//   auto session = Session::Create(std::move(socket));
//   session->Start([](Session& s, proto::Envelope m) { ... },
//                  [](Session& s, const std::string& reason) { ... });
//   if (!session->Deliver(message)) session->Abort("too slow");  // queue full
//
// Threading: the session's work runs on its socket's executor; run that io_context on one
// thread (or give the socket a strand). Deliver, Close and Abort may be called from any
// thread; the callbacks run on the executor.
//
// Ending: on_close is called exactly once, with the reason, whatever ends the session (peer
// EOF or reset, an oversize or malformed frame, a read timeout, an exception from on_message,
// Close or Abort). Failures caused by the peer are also logged once to stderr. After on_close
// the session drops both callbacks, so callbacks may hold a shared_ptr to it.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/net/asio.h"
#include "common/net/framing.h"
#include "proto/zerocast.pb.h"

namespace zc::net {

struct SessionOptions {
  uint32_t max_frame = kDefaultMaxFrame;  // largest frame accepted (and sent)
  // Bounds on frames queued or being written; Deliver refuses beyond either. An empty queue
  // always takes one frame, however large, so big messages can be sent one at a time.
  size_t max_queued_frames = 1024;
  size_t max_queued_bytes = size_t{64} << 20;
  // Close the session when nothing arrives for this long (0 = never). Peers send heartbeats.
  std::chrono::milliseconds read_timeout{0};
  // How long Close() waits for the queue to drain and the peer to hang up before it aborts.
  std::chrono::milliseconds close_timeout{5000};
  bool log_peer_failures = true;  // one stderr line when the peer or network ends the session
};

class Session : public std::enable_shared_from_this<Session> {
 public:
  using MessageHandler = std::function<void(Session& session, proto::Envelope message)>;
  using CloseHandler = std::function<void(Session& session, const std::string& reason)>;

  static std::shared_ptr<Session> Create(tcp::socket socket, SessionOptions options = {});
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Starts the reader and writer; call once. Frames delivered before Start are queued.
  void Start(MessageHandler on_message, CloseHandler on_close);

  // Queues one message; false when the queue is full or the session is closing, so the owner
  // can drop the message or the peer. Encodes on the caller's thread; throws ProtocolError if
  // the message is larger than max_frame or empty (a bug in the caller).
  bool Deliver(const proto::Envelope& message);

  // Graceful: stops taking messages, sends what is queued, half-closes and waits (up to
  // close_timeout) for the peer to hang up. Messages arriving meanwhile are dropped.
  void Close();
  // Immediate: drops the queue and closes the socket. `reason` goes to on_close.
  void Abort(std::string reason);

  // Frames larger than this are refused from now on (e.g. small before authentication).
  void set_max_frame(uint32_t max_frame);
  bool accepting() const;                            // false once closing or closed
  size_t queued_frames() const;                      // queued or being written
  const std::string& peer() const { return peer_; }  // "address:port", fixed at creation

 private:
  Session(tcp::socket socket, SessionOptions options);
  asio::awaitable<void> Reader();
  asio::awaitable<void> Writer();
  asio::awaitable<void> Watchdog();
  void BeginClose();
  // Ends the session (executor only); the first call wins.
  void Stop(const std::string& reason, bool peer_failure);

  tcp::socket socket_;
  FrameReader reader_;  // buffered: one read system call for every frame that has arrived
  asio::any_io_executor executor_;
  SessionOptions options_;
  std::string peer_;
  std::atomic<uint32_t> max_frame_;
  asio::steady_timer write_signal_;  // the writer sleeps on it; Deliver cancels it
  asio::steady_timer read_deadline_;
  asio::steady_timer close_deadline_;
  MessageHandler on_message_;
  CloseHandler on_close_;

  // Executor only.
  bool started_ = false;
  bool closing_ = false;  // Close() began; the queue drains, then half-close
  bool stopped_ = false;  // on_close has been called
  std::chrono::steady_clock::time_point last_receive_;

  mutable std::mutex mutex_;  // guards the queue and its bounds; taken by Deliver's threads
  std::deque<FrameBytes> queue_;
  size_t pending_frames_ = 0, pending_bytes_ = 0;  // queued + being written
  bool accepting_ = true;
  bool writer_waiting_ = false;
};

}  // namespace zc::net
