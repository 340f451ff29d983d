#include "common/net/framing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "tests/net/allocation_probe.h"
#include "tests/support/net_test_util.h"

namespace zc::net {
namespace {

using testing::AllocationProbe;
using testing::ConnectedPair;
using testing::RunTask;

proto::Envelope SampleTileResult(size_t pixel_bytes) {
  proto::Envelope envelope;
  auto* tile = envelope.mutable_tile_result();
  tile->set_job_id(7);
  tile->set_tile_index(42);
  tile->set_attempt(3);
  std::string pixels(pixel_bytes, '\0');
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<char>(i * 31 + 7);
  tile->set_pixels(pixels);
  tile->set_samples(123456789012ull);
  tile->set_busy_seconds(0.25);
  return envelope;
}

template <typename Bytes = std::vector<uint8_t>>
void WriteRaw(tcp::socket& socket, const Bytes& bytes) {
  asio::write(socket, asio::buffer(bytes));
}

std::vector<uint8_t> Header(uint32_t length) {
  return {static_cast<uint8_t>(length >> 24), static_cast<uint8_t>(length >> 16),
          static_cast<uint8_t>(length >> 8), static_cast<uint8_t>(length)};
}

std::vector<uint8_t> Framed(const std::string& body) {
  const std::vector<uint8_t> header = Header(static_cast<uint32_t>(body.size()));
  std::vector<uint8_t> frame(header.size() + body.size());
  std::copy(header.begin(), header.end(), frame.begin());
  std::copy(body.begin(), body.end(), frame.begin() + header.size());
  return frame;
}

ProtocolError::Kind ReadError(asio::io_context& io, tcp::socket& socket,
                              uint32_t max_frame = kDefaultMaxFrame) {
  try {
    RunTask(io, ReadFrame(socket, max_frame));
  } catch (const ProtocolError& e) {
    return e.kind();
  }
  ADD_FAILURE() << "ReadFrame succeeded";
  return ProtocolError::Kind::kSocket;
}

TEST(Framing, EncodeWritesBigEndianLength) {
  const proto::Envelope envelope = SampleTileResult(300);
  const FrameBytes frame = EncodeFrame(envelope);
  const size_t body = envelope.ByteSizeLong();
  ASSERT_EQ(frame.size(), kFrameHeaderBytes + body);
  EXPECT_EQ(std::vector<uint8_t>(frame.begin(), frame.begin() + 4),
            Header(static_cast<uint32_t>(body)));
  proto::Envelope parsed;
  ASSERT_TRUE(parsed.ParseFromArray(frame.data() + 4, static_cast<int>(body)));
  EXPECT_EQ(parsed.SerializeAsString(), envelope.SerializeAsString());
}

TEST(Framing, EncodeRefusesEmptyAndOversizeEnvelopes) {
  try {
    EncodeFrame(proto::Envelope());
    FAIL();
  } catch (const ProtocolError& e) {
    EXPECT_EQ(e.kind(), ProtocolError::Kind::kBadMessage);
  }
  try {
    EncodeFrame(SampleTileResult(2000), 1000);
    FAIL();
  } catch (const ProtocolError& e) {
    EXPECT_EQ(e.kind(), ProtocolError::Kind::kOversize);
  }
}

TEST(Framing, RoundTripOverRealSocket) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  proto::Envelope hello;
  hello.mutable_hello()->set_protocol_version(kProtocolVersion);
  hello.mutable_hello()->set_role(proto::ROLE_WORKER);
  hello.mutable_hello()->set_name("worker-1");
  hello.mutable_hello()->add_cached_volumes(std::string(64, 'a'));
  hello.mutable_hello()->add_cached_volumes(std::string(64, 'b'));
  hello.mutable_hello()->set_measured_speed(1.5e8);
  // 5 MiB exercises the reader's growing buffer.
  const std::vector<proto::Envelope> sent = {hello, SampleTileResult(17),
                                             SampleTileResult(5 << 20)};

  asio::co_spawn(
      io,
      [&]() -> asio::awaitable<void> {
        for (const auto& envelope : sent) co_await WriteFrame(a, envelope);
      },
      asio::detached);
  for (const auto& expected : sent) {
    const proto::Envelope got = RunTask(io, ReadFrame(b));
    EXPECT_EQ(got.body_case(), expected.body_case());
    EXPECT_EQ(got.SerializeAsString(), expected.SerializeAsString());
  }
}

TEST(Framing, FrameOfExactlyMaxIsAccepted) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  const FrameBytes frame = EncodeFrame(SampleTileResult(1000));
  const auto body = static_cast<uint32_t>(frame.size() - kFrameHeaderBytes);
  WriteRaw(a, frame);
  WriteRaw(a, frame);
  EXPECT_EQ(RunTask(io, ReadFrame(b, body)).tile_result().tile_index(), 42u);
  EXPECT_EQ(ReadError(io, b, body - 1), ProtocolError::Kind::kOversize);
}

TEST(Framing, FourGigabyteLengthIsRefusedWithoutAllocating) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  // Only the prefix arrives and the connection stays open: the reader must decide from the
  // four bytes alone, not wait for (or allocate) a body.
  WriteRaw(a, Header(0xffffffffu));
  AllocationProbe probe;
  try {
    RunTask(io, ReadFrame(b), std::chrono::seconds(5));
    FAIL() << "ReadFrame accepted a 4 GiB frame";
  } catch (const ProtocolError& e) {
    EXPECT_EQ(e.kind(), ProtocolError::Kind::kOversize);
    EXPECT_NE(std::string(e.what()).find("4294967295"), std::string::npos) << e.what();
  }
  EXPECT_GT(probe.largest(), 0u);  // the probe sees the coroutine's own small allocations
  EXPECT_LT(probe.largest(), size_t{64} << 10);
}

TEST(Framing, MemoryFollowsBytesReceivedNotBytesClaimed) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  WriteRaw(a, Header(60u << 20));                // allowed by the 64 MiB maximum...
  WriteRaw(a, std::vector<uint8_t>(100, 0x0a));  // ...but only 100 bytes come
  a.shutdown(tcp::socket::shutdown_send);
  AllocationProbe probe;
  EXPECT_EQ(ReadError(io, b), ProtocolError::Kind::kEof);
  EXPECT_LT(probe.largest(), size_t{1} << 20);
}

TEST(Framing, RandomBytesAreBadMessage) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  std::mt19937 rng(12345);
  std::string junk(256, '\0');
  for (char& c : junk) c = static_cast<char>(rng());
  ASSERT_FALSE(proto::Envelope().ParseFromString(junk)) << "pick another seed";
  WriteRaw(a, Framed(junk));
  EXPECT_EQ(ReadError(io, b), ProtocolError::Kind::kBadMessage);
}

TEST(Framing, JunkProtobufIsBadMessage) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  // An overlong varint tag, then an embedded message whose length runs past the frame.
  WriteRaw(a, Framed(std::string(12, '\xff')));
  EXPECT_EQ(ReadError(io, b), ProtocolError::Kind::kBadMessage);
  WriteRaw(a, Framed(std::string("\x0a\x7f\x08\x01", 4)));
  EXPECT_EQ(ReadError(io, b), ProtocolError::Kind::kBadMessage);
}

TEST(Framing, EnvelopeWithoutKnownBodyIsBadMessage) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  // Valid protobuf: field 99 (unknown) = 1; then field 1 with the wrong wire type (varint),
  // which protobuf keeps as an unknown field. Neither sets a body.
  WriteRaw(a, Framed(std::string("\x98\x06\x01", 3)));
  EXPECT_EQ(ReadError(io, b), ProtocolError::Kind::kBadMessage);
  WriteRaw(a, Framed(std::string("\x08\x01", 2)));
  EXPECT_EQ(ReadError(io, b), ProtocolError::Kind::kBadMessage);
}

TEST(Framing, ZeroLengthFrameIsBadMessage) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  WriteRaw(a, Header(0));
  EXPECT_EQ(ReadError(io, b), ProtocolError::Kind::kBadMessage);
}

TEST(Framing, TruncatedFrameIsEof) {
  asio::io_context io;
  auto [a, b] = ConnectedPair(io);
  FrameBytes frame = EncodeFrame(SampleTileResult(100));
  frame.resize(frame.size() - 10);
  WriteRaw(a, frame);
  a.shutdown(tcp::socket::shutdown_send);
  try {
    RunTask(io, ReadFrame(b));
    FAIL();
  } catch (const ProtocolError& e) {
    EXPECT_EQ(e.kind(), ProtocolError::Kind::kEof);
    EXPECT_NE(std::string(e.what()).find("frame body"), std::string::npos) << e.what();
  }
}

TEST(Framing, TruncatedHeaderAndCleanCloseAreEof) {
  asio::io_context io;
  {
    auto [a, b] = ConnectedPair(io);
    WriteRaw(a, {0, 0});
    a.shutdown(tcp::socket::shutdown_send);
    EXPECT_EQ(ReadError(io, b), ProtocolError::Kind::kEof);
  }
  {
    auto [a, b] = ConnectedPair(io);
    a.close();
    try {
      RunTask(io, ReadFrame(b));
      FAIL();
    } catch (const ProtocolError& e) {
      EXPECT_EQ(e.kind(), ProtocolError::Kind::kEof);
      EXPECT_NE(std::string(e.what()).find("between frames"), std::string::npos) << e.what();
    }
  }
}

// The header check and body parse that blocking readers (the cell servers) share with the
// asynchronous ones.
TEST(Framing, HeaderAndBodyChecksForOtherTransports) {
  proto::Envelope hb;
  hb.mutable_heartbeat()->set_sent_unix_ms(42);
  const FrameBytes frame = EncodeFrame(hb);
  EXPECT_EQ(CheckedFrameLength(frame.data(), kDefaultMaxFrame), frame.size() - kFrameHeaderBytes);
  const proto::Envelope back = ParseFrameBody(
      frame.data() + kFrameHeaderBytes, static_cast<uint32_t>(frame.size() - kFrameHeaderBytes));
  EXPECT_EQ(back.heartbeat().sent_unix_ms(), 42);
  const uint8_t zero[4] = {0, 0, 0, 0}, huge[4] = {0xff, 0xff, 0xff, 0xff};
  const auto kind_of = [](const auto& f) {
    try {
      f();
    } catch (const ProtocolError& e) {
      return e.kind();
    }
    return ProtocolError::Kind::kSocket;  // nothing thrown
  };
  EXPECT_EQ(kind_of([&] { CheckedFrameLength(zero, kDefaultMaxFrame); }),
            ProtocolError::Kind::kBadMessage);
  EXPECT_EQ(kind_of([&] { CheckedFrameLength(huge, kDefaultMaxFrame); }),
            ProtocolError::Kind::kOversize);
  const uint8_t junk[5] = {0xff, 0xff, 0xff, 0xff, 0xff};
  EXPECT_EQ(kind_of([&] { ParseFrameBody(junk, sizeof junk); }), ProtocolError::Kind::kBadMessage);
}

}  // namespace
}  // namespace zc::net
