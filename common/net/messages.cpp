#include "common/net/messages.h"

#include <chrono>

namespace zc::net {

proto::Envelope ErrorEnvelope(proto::ErrorCode code, const std::string& message, uint64_t job) {
  proto::Envelope e;
  e.mutable_error()->set_code(code);
  e.mutable_error()->set_message(message);
  e.mutable_error()->set_job_id(job);
  return e;
}

proto::Envelope HeartbeatEnvelope() {
  proto::Envelope e;
  e.mutable_heartbeat()->set_sent_unix_ms(std::chrono::duration_cast<std::chrono::milliseconds>(
                                              std::chrono::system_clock::now().time_since_epoch())
                                              .count());
  return e;
}

}  // namespace zc::net
