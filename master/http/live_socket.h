// One page's WebSocket (/ws, docs/live.md): the farm's state every half second, and the
// page's interactive session — each camera it sends becomes a farm job (the previous
// unfinished one is cancelled: the latest camera wins), whose tiles stream back as they
// arrive and whose finished frame follows whole.
//
// Messages to the page: text JSON {"type": "state" | "job" | "worker" | "frame" | "failed" |
// "error", ...}; binary: seven little-endian uint32 (kind 1 = tile, 2 = whole frame; the
// camera's sequence number; x, y, width, height; worker index) then width×height×4 bytes of
// RGBA. Messages from the page: {"type": "camera", "seq": N, "camera": {...}}
// (camera_request.h).
#pragma once

#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "common/net/asio.h"
#include "master/http/live_events.h"

namespace zc::master::http {

class LiveSocket : public std::enable_shared_from_this<LiveSocket> {
 public:
  using Stream = boost::beast::websocket::stream<boost::beast::tcp_stream>;
  static constexpr size_t kMaxMessageBytes = 64 * 1024;     // from the page
  static constexpr size_t kMaxQueuedTileBytes = 32u << 20;  // beyond: tiles dropped, not frames

  LiveSocket(Stream stream, const MasterAccess& master);
  // Runs until the page goes: reads the page's messages, sends the state and the frames.
  net::asio::awaitable<void> Run();
  void Close();

 private:
  net::asio::awaitable<void> ReadLoop();
  net::asio::awaitable<void> StateLoop();
  net::asio::awaitable<void> WriteLoop();
  net::asio::awaitable<void> OnCamera(const nlohmann::json& message);
  void OnTile(uint32_t seq, const TilePlaced& tile);
  void OnFinished(uint32_t seq, const FrameFinished& frame, const std::vector<uint8_t>& rgb);
  void OnFailed(uint32_t seq, const std::string& message);
  void SendJson(const nlohmann::json& message);
  void SendPixels(uint32_t kind, uint32_t seq, uint32_t x, uint32_t y, uint32_t width,
                  uint32_t height, uint32_t worker, const std::vector<uint8_t>& rgb);
  uint32_t WorkerIndex(const std::string& name);

  Stream ws_;
  const MasterAccess& master_;
  net::asio::steady_timer wake_writer_, state_timer_;
  struct Outgoing {
    bool binary;
    std::string bytes;
  };
  std::deque<Outgoing> queue_;
  size_t queued_bytes_ = 0;
  bool open_ = true;
  uint32_t seq_ = 0;     // the latest camera's
  uint64_t job_id_ = 0;  // its job, while it renders
  std::vector<std::string> worker_names_;
};

}  // namespace zc::master::http
