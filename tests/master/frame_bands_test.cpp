#include "master/frame_bands.h"

#include <gtest/gtest.h>

#include <numeric>
#include <string>

#include "tests/support/net_test_util.h"

namespace zc::master {
namespace {

namespace asio = net::asio;
using net::tcp;

proto::FrameResult Summary(uint32_t width, uint32_t height, uint32_t channels) {
  proto::FrameResult s;
  s.set_job_id(9);
  s.set_width(width);
  s.set_height(height);
  s.set_channels(channels);
  s.set_samples(1234);
  return s;
}

TEST(FrameBands, BandsHoldAtMost8MiBAndAtLeastOneRow) {
  EXPECT_EQ(RowsPerBand(4096 * 4 * 4), 128u);  // a 4096-wide RGBA float row: 64 KiB
  EXPECT_EQ(RowsPerBand(kBandBytes * 3), 1u);  // a row larger than a band still travels
}

TEST(FrameBands, EachBandIsItsRowsAndOnlyTheLastCarriesTheSummary) {
  const proto::FrameResult summary = Summary(3, 5, 1);
  std::vector<uint8_t> pixels(15);
  std::iota(pixels.begin(), pixels.end(), 0);
  const proto::Envelope first = FrameBand(summary, pixels, 0, 2);
  EXPECT_EQ(first.frame_result().pixels(), std::string("\x00\x01\x02\x03\x04\x05", 6));
  EXPECT_EQ(first.frame_result().samples(), 0u);
  EXPECT_EQ(first.frame_result().height(), 5u);
  const proto::Envelope last = FrameBand(summary, pixels, 2, 3);
  EXPECT_EQ(last.frame_result().row0(), 2u);
  EXPECT_EQ(last.frame_result().rows(), 3u);
  EXPECT_EQ(last.frame_result().pixels().size(), 9u);
  EXPECT_EQ(last.frame_result().samples(), 1234u);
  EXPECT_EQ(last.frame_result().job_id(), 9u);
}

// Over a real connection: a frame of 20 MiB arrives in three bands, in order, whole.
TEST(FrameBands, AFrameLargerThanABandArrivesWholeInOrder) {
  asio::io_context io;
  auto [master_end, client_end] = net::testing::ConnectedPair(io);
  auto sender = net::Session::Create(std::move(master_end));
  auto receiver = net::Session::Create(std::move(client_end));
  const uint32_t width = 1024, height = 1280;  // RGBA float: 16 KiB a row, 20 MiB
  const proto::FrameResult summary = Summary(width, height, 4);
  std::vector<uint8_t> pixels(size_t{width} * height * 16);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint8_t>(i * 7 + i / 4093);
  std::vector<uint8_t> received;
  int bands = 0;
  bool complete = false, recycled = false;
  receiver->Start(
      [&](net::Session&, proto::Envelope m) {
        const auto& band = m.frame_result();
        EXPECT_EQ(band.row0() * size_t{width} * 16, received.size());
        received.insert(received.end(), band.pixels().begin(), band.pixels().end());
        ++bands;
        complete = band.row0() + band.rows() == height;
        if (complete) EXPECT_EQ(band.samples(), 1234u);
      },
      [](net::Session&, const std::string&) {});
  sender->Start([](net::Session&, proto::Envelope) {}, [](net::Session&, const std::string&) {});
  const std::vector<uint8_t> expected = pixels;
  asio::co_spawn(
      io,
      SendFrame(sender, summary, std::move(pixels),
                [&](std::vector<uint8_t> buffer) { recycled = buffer.size() == expected.size(); }),
      asio::detached);
  ASSERT_TRUE(net::testing::RunUntil(io, [&] { return complete && recycled; }));
  EXPECT_EQ(bands, 3);
  EXPECT_TRUE(received == expected);
  sender->Abort("done");
  receiver->Abort("done");
  net::testing::RunUntil(io, [&] { return !sender->accepting() && !receiver->accepting(); });
}

}  // namespace
}  // namespace zc::master
