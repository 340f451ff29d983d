// Length-prefixed protobuf framing (docs/design.md §6): a 4-byte big-endian length, then one
// serialized zc::proto::Envelope of exactly that many bytes.
//
// The reader checks the length against a maximum before it allocates anything, and even then
// grows its buffer only as bytes actually arrive, so a peer that claims 64 MiB and sends ten
// bytes costs ten bytes. Zero-length frames are refused: they can only encode an Envelope with
// no body, which means nothing (a message type a newer peer knows and we do not parses the same
// way; protocol versions are checked at Hello, so that is a bug or an attack either way).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/net/asio.h"
#include "common/util/check.h"
#include "proto/zerocast.pb.h"

namespace zc::net {

inline constexpr uint32_t kFrameHeaderBytes = 4;
inline constexpr uint32_t kDefaultMaxFrame = uint32_t{64} << 20;  // 64 MiB of Envelope
// Protobuf cannot parse more than 2 GiB; max_frame arguments are checked against this.
inline constexpr uint32_t kMaxFrameLimit = 0x7fffffff;
inline constexpr uint32_t kProtocolVersion = proto::PROTOCOL_VERSION;

// Allocates without value-initializing: a frame's bytes are all written by the serializer,
// and zero-filling a multi-megabyte frame first costs a pass over it (and its page faults).
template <typename T>
struct DefaultInitAllocator : std::allocator<T> {
  template <typename U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  using std::allocator<T>::allocator;
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using FrameBytes = std::vector<uint8_t, DefaultInitAllocator<uint8_t>>;

// A peer broke the framing or the connection failed. Expected on a network: the owner closes
// that one connection and logs `what()`, which says which of these happened.
class ProtocolError : public Error {
 public:
  enum class Kind {
    kEof,         // the connection ended: cleanly between frames, or mid-frame (truncated)
    kOversize,    // a length prefix above the maximum frame size
    kBadMessage,  // bytes that are not an Envelope, or an Envelope without a body
    kSocket,      // any other transport failure (reset, aborted, ...): see code()
  };
  ProtocolError(Kind kind, const std::string& message, error_code code = {})
      : Error(message), kind_(kind), code_(code) {}
  Kind kind() const { return kind_; }
  error_code code() const { return code_; }

 private:
  Kind kind_;
  error_code code_;
};

const char* KindName(ProtocolError::Kind kind);

// The frame for `envelope`: length prefix and body. Throws ProtocolError kOversize if the
// Envelope is larger than max_frame (the peer would refuse it) and kBadMessage if it has no body.
FrameBytes EncodeFrame(const proto::Envelope& envelope, uint32_t max_frame = kDefaultMaxFrame);

// The body length of a frame from its 4-byte header. Throws ProtocolError kBadMessage for 0
// and kOversize above max_frame (checked before anything is allocated).
uint32_t CheckedFrameLength(const uint8_t* header, uint32_t max_frame);
// The Envelope of a frame's body. Throws ProtocolError kBadMessage when the bytes do not parse
// or carry no known message. (For readers of other transports, e.g. blocking sockets.)
proto::Envelope ParseFrameBody(const uint8_t* body, uint32_t length);

// Reads exactly one frame. Throws ProtocolError (kEof, kOversize, kBadMessage, kSocket).
asio::awaitable<proto::Envelope> ReadFrame(tcp::socket& socket,
                                           uint32_t max_frame = kDefaultMaxFrame);

// Reads frames from one socket through a buffer: one read system call fetches as many frames
// as have arrived (a session's reader). Same checks and errors as ReadFrame; the bytes past the
// frame returned stay buffered for the next call, so use one reader per socket, for good.
class FrameReader {
 public:
  asio::awaitable<proto::Envelope> Read(tcp::socket& socket, uint32_t max_frame = kDefaultMaxFrame);
  // The same, with the limit read when the frame's header has arrived, not when the read
  // starts: a session whose handler runs elsewhere may raise it while this read waits.
  asio::awaitable<proto::Envelope> Read(tcp::socket& socket,
                                        const std::atomic<uint32_t>& max_frame);

 private:
  asio::awaitable<void> Fill(tcp::socket& socket, size_t frame_bytes, const std::string& doing);
  std::unique_ptr<uint8_t[]> buffer_;  // not zero-filled: only [begin_, end_) is ever read
  size_t capacity_ = 0;
  size_t begin_ = 0, end_ = 0;  // buffered bytes not yet returned
};

// Writes one frame (for linear code such as a handshake; sessions queue through Session).
// Throws ProtocolError kSocket on a transport failure, or as EncodeFrame does.
asio::awaitable<void> WriteFrame(tcp::socket& socket, const proto::Envelope& envelope,
                                 uint32_t max_frame = kDefaultMaxFrame);

}  // namespace zc::net
