#include "master/frame_bands.h"

#include <algorithm>
#include <chrono>

namespace zc::master {

uint32_t RowsPerBand(size_t row_bytes) {
  return static_cast<uint32_t>(std::max<size_t>(1, kBandBytes / std::max<size_t>(1, row_bytes)));
}

proto::Envelope FrameBand(const proto::FrameResult& summary, std::span<const uint8_t> pixels,
                          uint32_t row0, uint32_t rows) {
  const size_t row_bytes = pixels.size() / summary.height();
  proto::Envelope e;
  auto* band = e.mutable_frame_result();
  if (row0 + rows == summary.height()) *band = summary;
  band->set_job_id(summary.job_id());
  band->set_width(summary.width());
  band->set_height(summary.height());
  band->set_channels(summary.channels());
  band->set_row0(row0);
  band->set_rows(rows);
  band->set_pixels(pixels.data() + row0 * row_bytes, rows * row_bytes);
  return e;
}

net::asio::awaitable<void> SendFrame(std::shared_ptr<net::Session> session,
                                     proto::FrameResult summary, std::vector<uint8_t> pixels,
                                     std::function<void(std::vector<uint8_t>)> recycle) {
  namespace asio = net::asio;
  const uint32_t band = RowsPerBand(pixels.size() / summary.height());
  asio::steady_timer wait(co_await asio::this_coro::executor);
  for (uint32_t row0 = 0; row0 < summary.height(); row0 += band) {
    while (session->accepting() && session->queued_frames() > 2) {
      wait.expires_after(std::chrono::milliseconds(2));
      co_await wait.async_wait(asio::use_awaitable);
    }
    if (!session->accepting()) co_return;
    const uint32_t rows = std::min(band, summary.height() - row0);
    session->Deliver(FrameBand(summary, pixels, row0, rows));
  }
  recycle(std::move(pixels));
}

}  // namespace zc::master
