// The farm's frame parser and message decoding (common/net/framing.h): the input is the bytes a
// peer sends, a 4-byte length prefix and a body, read as FrameReader and the blocking reader read
// them. An Envelope that parses must re-encode to a frame that parses to the same Envelope.
#include <cstdlib>
#include <string>

#include "common/net/framing.h"
#include "common/util/check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using zc::net::ProtocolError;
  if (size < zc::net::kFrameHeaderBytes) return 0;
  // A small maximum, so that the fuzzer also meets the oversize refusal.
  constexpr uint32_t kMaxFrame = 1 << 16;
  uint32_t length;
  zc::proto::Envelope envelope;
  try {
    length = zc::net::CheckedFrameLength(data, kMaxFrame);
    if (length > size - zc::net::kFrameHeaderBytes) return 0;  // the reader would wait for more
    envelope = zc::net::ParseFrameBody(data + zc::net::kFrameHeaderBytes, length);
  } catch (const ProtocolError&) {
    return 0;
  }
  // What parsed re-encodes (it may be larger than the original: unknown fields are kept, default
  // values dropped) and parses back to the same message.
  zc::net::FrameBytes frame;
  try {
    frame = zc::net::EncodeFrame(envelope, zc::net::kMaxFrameLimit);
  } catch (const ProtocolError&) {
    std::abort();  // a parsed Envelope always has a body and fits the limit
  }
  const uint32_t again_length = zc::net::CheckedFrameLength(frame.data(), zc::net::kMaxFrameLimit);
  if (again_length + zc::net::kFrameHeaderBytes != frame.size()) std::abort();
  const zc::proto::Envelope again =
      zc::net::ParseFrameBody(frame.data() + zc::net::kFrameHeaderBytes, again_length);
  if (again.SerializeAsString() != envelope.SerializeAsString()) std::abort();
  return 0;
}
