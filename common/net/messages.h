// Envelopes every peer sends the same way.
#pragma once

#include <cstdint>
#include <string>

#include "proto/zerocast.pb.h"

namespace zc::net {

// An Error message: what went wrong, in words a user can act on; job 0 = no job.
proto::Envelope ErrorEnvelope(proto::ErrorCode code, const std::string& message, uint64_t job = 0);

// A Heartbeat stamped with the sender's wall clock (docs/design.md §6: every 2 s either way).
proto::Envelope HeartbeatEnvelope();

}  // namespace zc::net
