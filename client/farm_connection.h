// The client's side of the farm protocol: a blocking connection to a master, authenticated
// as a client. Every failure is a zc::Error that says what failed.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "common/util/check.h"
#include "proto/zerocast.pb.h"

namespace zc::client {

class FarmConnection {
 public:
  // Connects to HOST:PORT, answers the challenge with the token file's secret (none: empty
  // secret, accepted only by a master without a token) and says hello.
  FarmConnection(const std::string& master, const std::string& token_file);
  ~FarmConnection();
  void Send(const proto::Envelope& message);
  using Deadline = std::chrono::steady_clock::time_point;
  // Blocks for the next message; throws zc::Error if the master closes the connection, and
  // TimedOut once `deadline` passes (the connection is then unusable).
  proto::Envelope Receive(Deadline deadline = Deadline::max());
  // Receive(), but an Error message becomes a thrown zc::Error with the master's words.
  proto::Envelope ReceiveOrThrow(Deadline deadline = Deadline::max());

  struct TimedOut : Error {
    using Error::Error;
  };

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace zc::client
