#include "master/http/live_socket.h"

#include <cstring>

#include "common/util/check.h"
#include "master/http/camera_request.h"
#include "master/http/on_executor.h"

namespace zc::master::http {

namespace asio = net::asio;
namespace beast = boost::beast;
using net::error_code;

LiveSocket::LiveSocket(Stream stream, const MasterAccess& master)
    : ws_(std::move(stream)),
      master_(master),
      wake_writer_(ws_.get_executor()),
      state_timer_(ws_.get_executor()) {
  ws_.read_message_max(kMaxMessageBytes);
  wake_writer_.expires_at(asio::steady_timer::time_point::max());
}

asio::awaitable<void> LiveSocket::Run() {
  auto self = shared_from_this();
  beast::get_lowest_layer(ws_).expires_never();  // the WebSocket's own timeouts take over
  ws_.set_option(beast::websocket::stream_base::timeout::suggested(beast::role_type::server));
  asio::co_spawn(ws_.get_executor(), WriteLoop(), asio::detached);
  asio::co_spawn(ws_.get_executor(), StateLoop(), asio::detached);
  co_await ReadLoop();
  Close();
  if (job_id_ != 0) {
    const uint64_t id = job_id_;
    job_id_ = 0;
    co_await OnExecutor(master_.executor, [this, id] {
      master_.cancel(id);
      return 0;
    });
  }
}

void LiveSocket::Close() {
  if (!open_) return;
  open_ = false;
  wake_writer_.cancel();
  state_timer_.cancel();
  error_code ignored;
  beast::get_lowest_layer(ws_).socket().shutdown(net::tcp::socket::shutdown_both, ignored);
}

asio::awaitable<void> LiveSocket::ReadLoop() {
  auto self = shared_from_this();
  beast::flat_buffer buffer;
  while (open_) {
    error_code ec;
    buffer.clear();
    co_await ws_.async_read(buffer, asio::redirect_error(asio::use_awaitable, ec));
    if (ec) co_return;
    if (!ws_.got_text()) {
      SendJson({{"type", "error"}, {"message", "the page sends JSON text messages only"}});
      continue;
    }
    const auto message = nlohmann::json::parse(beast::buffers_to_string(buffer.data()), nullptr,
                                               /*allow_exceptions=*/false);
    if (!message.is_object() || !message.contains("type")) {
      SendJson({{"type", "error"}, {"message", "a message must be a JSON object with a 'type'"}});
      continue;
    }
    if (message["type"] == "camera")
      co_await OnCamera(message);
    else
      SendJson({{"type", "error"}, {"message", "unknown message type " + message["type"].dump()}});
  }
}

asio::awaitable<void> LiveSocket::StateLoop() {
  auto self = shared_from_this();
  for (int tick = 0; open_; ++tick) {
    const bool with_volumes = tick % 10 == 0;  // a directory scan: every 5 s is enough
    nlohmann::json state = co_await OnExecutor(master_.executor, [this, with_volumes] {
      nlohmann::json s = {{"type", "state"},
                          {"workers", master_.listing(proto::LIST_WORKERS)},
                          {"jobs", master_.listing(proto::LIST_JOBS)}};
      if (with_volumes) s["volumes"] = master_.listing(proto::LIST_VOLUMES);
      return s;
    });
    if (!open_) co_return;
    SendJson(state);
    state_timer_.expires_after(std::chrono::milliseconds(500));
    error_code ec;
    co_await state_timer_.async_wait(asio::redirect_error(asio::use_awaitable, ec));
  }
}

asio::awaitable<void> LiveSocket::WriteLoop() {
  auto self = shared_from_this();
  while (open_) {
    if (queue_.empty()) {
      error_code ec;
      co_await wake_writer_.async_wait(asio::redirect_error(asio::use_awaitable, ec));
      continue;
    }
    Outgoing next = std::move(queue_.front());
    queue_.pop_front();
    queued_bytes_ -= next.bytes.size();
    ws_.binary(next.binary);
    error_code ec;
    co_await ws_.async_write(asio::buffer(next.bytes),
                             asio::redirect_error(asio::use_awaitable, ec));
    if (ec) {
      Close();
      co_return;
    }
  }
}

asio::awaitable<void> LiveSocket::OnCamera(const nlohmann::json& message) {
  proto::JobSubmit job;
  const uint32_t seq = message.contains("seq") && message["seq"].is_number_unsigned()
                           ? message["seq"].get<uint32_t>()
                           : seq_ + 1;
  try {
    if (!message.contains("camera")) throw Error("a camera message has no field 'camera'");
    job = JobFromCamera(message["camera"]);
  } catch (const Error& e) {
    SendJson({{"type", "error"}, {"seq", seq}, {"message", e.what()}});
    co_return;
  }
  seq_ = seq;
  const uint64_t previous = job_id_;
  job_id_ = 0;
  const std::weak_ptr<LiveSocket> weak = weak_from_this();
  const asio::any_io_executor home = ws_.get_executor();
  WebJobSink sink;
  sink.tile = [weak, home, seq](TilePlaced tile) {
    asio::post(home, [weak, seq, tile = std::move(tile)] {
      if (auto s = weak.lock()) s->OnTile(seq, tile);
    });
  };
  sink.finished = [weak, home, seq](FrameFinished frame, std::vector<uint8_t> rgb) {
    asio::post(home, [weak, seq, frame = std::move(frame), rgb = std::move(rgb)] {
      if (auto s = weak.lock()) s->OnFinished(seq, frame, rgb);
    });
  };
  sink.failed = [weak, home, seq](std::string why) {
    asio::post(home, [weak, seq, why = std::move(why)] {
      if (auto s = weak.lock()) s->OnFailed(seq, why);
    });
  };
  struct Submitted {
    uint64_t id = 0;
    std::string error;
  };
  // The previous camera's frame is obsolete: cancelled (its tiles revoked) in the same turn
  // of the master's strand that queues the new one.
  // Named, not a temporary of the co_await expression: g++ 12 destroys such temporaries twice.
  auto submit = [this, previous, &job, sink = std::move(sink)] {
    Submitted s;
    if (previous != 0) master_.cancel(previous);
    try {
      s.id = master_.submit(job, sink);
    } catch (const std::exception& e) {
      s.error = e.what();
    }
    return s;
  };
  const Submitted submitted = co_await OnExecutor(master_.executor, std::move(submit));
  if (!submitted.error.empty()) {
    SendJson({{"type", "error"}, {"seq", seq}, {"message", submitted.error}});
    co_return;
  }
  if (seq_ == seq) job_id_ = submitted.id;
  SendJson({{"type", "job"},
            {"seq", seq},
            {"job", submitted.id},
            {"width", job.width()},
            {"height", job.height()}});
}

uint32_t LiveSocket::WorkerIndex(const std::string& name) {
  for (size_t i = 0; i < worker_names_.size(); ++i)
    if (worker_names_[i] == name) return static_cast<uint32_t>(i);
  worker_names_.push_back(name);
  SendJson({{"type", "worker"}, {"index", worker_names_.size() - 1}, {"name", name}});
  return static_cast<uint32_t>(worker_names_.size() - 1);
}

void LiveSocket::OnTile(uint32_t seq, const TilePlaced& tile) {
  if (seq != seq_ || queued_bytes_ > kMaxQueuedTileBytes) return;  // obsolete, or page behind
  SendPixels(1, seq, tile.x, tile.y, tile.width, tile.height, WorkerIndex(tile.worker), tile.rgb);
}

void LiveSocket::OnFinished(uint32_t seq, const FrameFinished& frame,
                            const std::vector<uint8_t>& rgb) {
  if (seq != seq_) return;
  job_id_ = 0;
  // The whole frame, background tiles included: what the page shows is exactly the frame.
  SendPixels(2, seq, 0, 0, frame.width, frame.height, 0, rgb);
  SendJson({{"type", "frame"},
            {"seq", seq},
            {"job", frame.job_id},
            {"seconds", frame.seconds},
            {"width", frame.width},
            {"height", frame.height}});
}

void LiveSocket::OnFailed(uint32_t seq, const std::string& message) {
  if (seq != seq_) return;
  job_id_ = 0;
  SendJson({{"type", "failed"}, {"seq", seq}, {"message", message}});
}

void LiveSocket::SendJson(const nlohmann::json& message) {
  if (!open_) return;
  std::string text = message.dump();
  queued_bytes_ += text.size();
  queue_.push_back({false, std::move(text)});
  wake_writer_.cancel_one();
}

void LiveSocket::SendPixels(uint32_t kind, uint32_t seq, uint32_t x, uint32_t y, uint32_t width,
                            uint32_t height, uint32_t worker, const std::vector<uint8_t>& rgb) {
  if (!open_ || rgb.size() != static_cast<size_t>(width) * height * 3) return;
  const uint32_t header[7] = {kind, seq, x, y, width, height, worker};
  std::string bytes(sizeof header + static_cast<size_t>(width) * height * 4, '\0');
  std::memcpy(bytes.data(), header, sizeof header);  // little-endian hosts only (x86-64, arm64)
  char* rgba = bytes.data() + sizeof header;
  for (size_t i = 0, n = static_cast<size_t>(width) * height; i < n; ++i) {
    rgba[4 * i] = static_cast<char>(rgb[3 * i]);
    rgba[4 * i + 1] = static_cast<char>(rgb[3 * i + 1]);
    rgba[4 * i + 2] = static_cast<char>(rgb[3 * i + 2]);
    rgba[4 * i + 3] = static_cast<char>(255);
  }
  queued_bytes_ += bytes.size();
  queue_.push_back({true, std::move(bytes)});
  wake_writer_.cancel_one();
}

}  // namespace zc::master::http
