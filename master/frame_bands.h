// A finished frame travels to its client in bands of rows (protocol 2): each at most
// kBandBytes, sent when the client's write queue has room, so a 4096² float frame never needs
// one giant message. The last band carries the frame's summary (counters, workers, times).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "common/net/asio.h"
#include "common/net/session.h"
#include "proto/zerocast.pb.h"

namespace zc::master {

inline constexpr size_t kBandBytes = size_t{8} << 20;

// Rows per band for rows of `row_bytes` (at least one).
uint32_t RowsPerBand(size_t row_bytes);

// Rows [row0, row0 + rows) of `pixels` (the whole frame, rows top to bottom) as a FrameResult;
// the band that ends the frame carries `summary` too.
proto::Envelope FrameBand(const proto::FrameResult& summary, std::span<const uint8_t> pixels,
                          uint32_t row0, uint32_t rows);

// Sends the frame band after band on `session` (from the caller's executor), waiting while
// more than two frames are queued; then hands the buffer to `recycle`. Stops early when the
// session closes.
net::asio::awaitable<void> SendFrame(std::shared_ptr<net::Session> session,
                                     proto::FrameResult summary, std::vector<uint8_t> pixels,
                                     std::function<void(std::vector<uint8_t>)> recycle);

}  // namespace zc::master
