#include "common/net/framing.h"

#include <algorithm>
#include <array>
#include <cstring>

namespace zc::net {
namespace {

// The first read of a body allocates at most this much; later reads double what has arrived.
constexpr size_t kFirstBodyChunk = size_t{64} << 10;

std::string Bytes(uint64_t n) {
  return std::to_string(n) + " bytes";
}

// A transport failure while `doing` (e.g. "reading a frame header"), with how far it got.
ProtocolError TransportError(const error_code& ec, const std::string& doing) {
  if (ec == asio::error::eof) {
    return ProtocolError(ProtocolError::Kind::kEof, "connection closed by peer " + doing, ec);
  }
  return ProtocolError(ProtocolError::Kind::kSocket,
                       "connection failed " + doing + ": " + ec.message(), ec);
}

}  // namespace

uint32_t CheckedFrameLength(const uint8_t* header, uint32_t max_frame) {
  const uint32_t length = uint32_t{header[0]} << 24 | uint32_t{header[1]} << 16 |
                          uint32_t{header[2]} << 8 | uint32_t{header[3]};
  if (length == 0) {
    throw ProtocolError(ProtocolError::Kind::kBadMessage, "received an empty frame");
  }
  if (length > max_frame) {
    throw ProtocolError(
        ProtocolError::Kind::kOversize,
        "frame length " + Bytes(length) + " exceeds the maximum of " + Bytes(max_frame));
  }
  return length;
}

proto::Envelope ParseFrameBody(const uint8_t* body, uint32_t length) {
  proto::Envelope envelope;
  if (!envelope.ParseFromArray(body, static_cast<int>(length))) {
    throw ProtocolError(ProtocolError::Kind::kBadMessage,
                        "frame of " + Bytes(length) + " is not a valid Envelope");
  }
  if (envelope.body_case() == proto::Envelope::BODY_NOT_SET) {
    throw ProtocolError(
        ProtocolError::Kind::kBadMessage,
        "frame of " + Bytes(length) + " holds no known message (another protocol version?)");
  }
  return envelope;
}

const char* KindName(ProtocolError::Kind kind) {
  switch (kind) {
    case ProtocolError::Kind::kEof:
      return "eof";
    case ProtocolError::Kind::kOversize:
      return "oversize";
    case ProtocolError::Kind::kBadMessage:
      return "bad message";
    case ProtocolError::Kind::kSocket:
      return "socket";
  }
  return "unknown";
}

FrameBytes EncodeFrame(const proto::Envelope& envelope, uint32_t max_frame) {
  ZC_CHECK(max_frame <= kMaxFrameLimit);
  if (envelope.body_case() == proto::Envelope::BODY_NOT_SET) {
    throw ProtocolError(ProtocolError::Kind::kBadMessage, "refusing to send an empty Envelope");
  }
  const size_t size = envelope.ByteSizeLong();
  if (size > max_frame) {
    throw ProtocolError(
        ProtocolError::Kind::kOversize,
        "message of " + Bytes(size) + " exceeds the maximum frame of " + Bytes(max_frame));
  }
  FrameBytes frame(kFrameHeaderBytes + size);
  const auto length = static_cast<uint32_t>(size);
  frame[0] = static_cast<uint8_t>(length >> 24);
  frame[1] = static_cast<uint8_t>(length >> 16);
  frame[2] = static_cast<uint8_t>(length >> 8);
  frame[3] = static_cast<uint8_t>(length);
  ZC_CHECK(envelope.SerializeWithCachedSizesToArray(frame.data() + kFrameHeaderBytes) ==
           frame.data() + frame.size());
  return frame;
}

asio::awaitable<proto::Envelope> ReadFrame(tcp::socket& socket, uint32_t max_frame) {
  ZC_CHECK(max_frame <= kMaxFrameLimit);
  std::array<uint8_t, kFrameHeaderBytes> header{};
  error_code ec;
  const size_t got_header = co_await asio::async_read(
      socket, asio::buffer(header), asio::redirect_error(asio::use_awaitable, ec));
  if (ec) {
    throw TransportError(ec, got_header == 0 ? "between frames"
                                             : "in a frame header (" + Bytes(got_header) + " of " +
                                                   Bytes(kFrameHeaderBytes) + ")");
  }
  const uint32_t length = CheckedFrameLength(header.data(), max_frame);

  // Memory follows the bytes that arrive, not the length the peer claims.
  std::vector<uint8_t> body;
  size_t have = 0;
  while (have < length) {
    const size_t chunk = std::min<size_t>(length - have, std::max(kFirstBodyChunk, have));
    body.resize(have + chunk);
    have += co_await asio::async_read(socket, asio::buffer(body.data() + have, chunk),
                                      asio::redirect_error(asio::use_awaitable, ec));
    if (ec) {
      throw TransportError(ec, "in a frame body (" + Bytes(have) + " of " + Bytes(length) + ")");
    }
  }

  co_return ParseFrameBody(body.data(), length);
}

asio::awaitable<proto::Envelope> FrameReader::Read(tcp::socket& socket, uint32_t max_frame) {
  const std::atomic<uint32_t> limit{max_frame};
  co_return co_await Read(socket, limit);
}

asio::awaitable<proto::Envelope> FrameReader::Read(tcp::socket& socket,
                                                   const std::atomic<uint32_t>& max_frame_now) {
  // (What each read is for is built in a named local: g++ 12 mishandles temporaries inside
  // co_await operands.)
  while (end_ - begin_ < kFrameHeaderBytes) {
    const size_t got = end_ - begin_;
    std::string doing = "between frames";
    if (got > 0)
      doing = "in a frame header (" + Bytes(got) + " of " + Bytes(kFrameHeaderBytes) + ")";
    co_await Fill(socket, kFrameHeaderBytes, doing);
  }
  // The limit as it is when the header is here (a handler may have raised it meanwhile).
  const uint32_t max_frame = max_frame_now.load();
  ZC_CHECK(max_frame <= kMaxFrameLimit);
  const uint32_t length = CheckedFrameLength(buffer_.get() + begin_, max_frame);
  const size_t frame = kFrameHeaderBytes + size_t{length};
  while (end_ - begin_ < frame) {
    std::string doing = "in a frame body (" + Bytes(end_ - begin_ - kFrameHeaderBytes) + " of " +
                        Bytes(length) + ")";
    co_await Fill(socket, frame, doing);
  }
  proto::Envelope envelope = ParseFrameBody(buffer_.get() + begin_ + kFrameHeaderBytes, length);
  begin_ += frame;
  if (begin_ == end_) {
    begin_ = end_ = 0;
    if (capacity_ > kFirstBodyChunk * 64) {  // a big frame passed (4 MiB+): let it go
      buffer_.reset();
      capacity_ = 0;
    }
  }
  co_return envelope;
}

asio::awaitable<void> FrameReader::Fill(tcp::socket& socket, size_t frame_bytes,
                                        const std::string& doing) {
  const size_t have = end_ - begin_;
  if (begin_ > 0 && capacity_ - begin_ < frame_bytes) {  // keep the frame's start in front
    std::memmove(buffer_.get(), buffer_.get() + begin_, have);
    begin_ = 0;
    end_ = have;
  }
  // Memory follows the bytes that arrive, not the length the peer claims: at most double.
  const size_t want = end_ + std::max(kFirstBodyChunk, std::min(frame_bytes - have, have));
  if (capacity_ < want && capacity_ - end_ < kFirstBodyChunk / 4) {
    const size_t grown = std::max(want, capacity_ + capacity_ / 2);
    std::unique_ptr<uint8_t[]> bigger(new uint8_t[grown]);
    if (have > 0) std::memcpy(bigger.get(), buffer_.get() + begin_, have);
    buffer_ = std::move(bigger);
    capacity_ = grown;
    begin_ = 0;
    end_ = have;
  }
  error_code ec;
  const size_t n =
      co_await socket.async_read_some(asio::buffer(buffer_.get() + end_, capacity_ - end_),
                                      asio::redirect_error(asio::use_awaitable, ec));
  if (ec) throw TransportError(ec, doing);
  end_ += n;
}

asio::awaitable<void> WriteFrame(tcp::socket& socket, const proto::Envelope& envelope,
                                 uint32_t max_frame) {
  const FrameBytes frame = EncodeFrame(envelope, max_frame);
  error_code ec;
  co_await asio::async_write(socket, asio::buffer(frame),
                             asio::redirect_error(asio::use_awaitable, ec));
  if (ec) throw TransportError(ec, "while writing a frame");
}

}  // namespace zc::net
