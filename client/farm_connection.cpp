#include "client/farm_connection.h"

#include <chrono>
#include <cstdlib>
#include <future>

#include "common/net/address.h"
#include "common/net/asio.h"
#include "common/net/auth.h"
#include "common/net/framing.h"
#include "common/net/messages.h"
#include "common/util/check.h"

namespace zc::client {

struct FarmConnection::Impl {
  net::asio::io_context io;
  net::tcp::socket socket{io};
  std::string master;
  // When the client last said something: heartbeats are due 2 s after it, however much the
  // master sends meanwhile (progress every 100 ms must not keep the client silent).
  std::chrono::steady_clock::time_point last_sent = std::chrono::steady_clock::now();

  template <typename T>
  T Run(net::asio::awaitable<T> op) {
    auto f = net::asio::co_spawn(io, std::move(op), net::asio::use_future);
    io.restart();
    io.run();
    return f.get();
  }
};

FarmConnection::FarmConnection(const std::string& master, const std::string& token_file)
    : impl_(std::make_unique<Impl>()) {
  impl_->master = master;
  const char* env_master = std::getenv("ZEROCAST_MASTER");
  const net::HostPort hp = net::ParseMasterAddress(
      master, env_master && master == env_master ? "ZEROCAST_MASTER" : "--master");
  const std::string secret = token_file.empty() ? std::string() : net::ReadTokenFile(token_file);
  try {
    Impl* impl = impl_.get();
    impl->Run(
        [impl, hp]() -> net::asio::awaitable<void> { impl->socket = co_await net::Connect(hp); }());
  } catch (const std::exception& e) {
    throw Error("cannot reach the master at " + master + ": " + e.what());
  }
  const proto::Envelope challenge = Receive();
  if (!challenge.has_challenge())
    throw Error("the master at " + master + " did not send a challenge");
  proto::Envelope answer;
  *answer.mutable_auth_response() =
      net::AnswerChallenge(secret, challenge.challenge(), proto::ROLE_CLIENT, "zerocast");
  Send(answer);
  const proto::Envelope result = Receive();
  if (!result.has_auth_result() || !result.auth_result().ok())
    throw Error("the master at " + master + " refused the token" +
                (result.has_auth_result() && !result.auth_result().message().empty()
                     ? ": " + result.auth_result().message()
                     : std::string()));
  proto::Envelope hello;
  hello.mutable_hello()->set_protocol_version(net::kProtocolVersion);
  hello.mutable_hello()->set_role(proto::ROLE_CLIENT);
  hello.mutable_hello()->set_name("zerocast");
  Send(hello);
}

FarmConnection::~FarmConnection() = default;

void FarmConnection::Send(const proto::Envelope& m) {
  try {
    impl_->Run(net::WriteFrame(impl_->socket, m));
    impl_->last_sent = std::chrono::steady_clock::now();
  } catch (const std::exception& e) {
    throw Error("lost the connection to the master at " + impl_->master + ": " + e.what());
  }
}

proto::Envelope FarmConnection::Receive() {
  Impl& impl = *impl_;
  // A frame can take longer than the master's dead-peer timeout (10 s): while it waits, the
  // client says it is alive every 2 s, as workers do.
  if (std::chrono::steady_clock::now() - impl.last_sent >= std::chrono::seconds(2))
    Send(net::HeartbeatEnvelope());  // due already: messages kept arriving
  net::asio::steady_timer beat(impl.io);
  bool received = false;
  auto heartbeats = [&]() -> net::asio::awaitable<void> {
    while (!received) {
      beat.expires_at(impl.last_sent + std::chrono::seconds(2));
      net::error_code ec;
      co_await beat.async_wait(net::asio::redirect_error(net::asio::use_awaitable, ec));
      if (ec || received) co_return;
      const proto::Envelope h = net::HeartbeatEnvelope();
      try {
        co_await net::WriteFrame(impl.socket, h);
        impl.last_sent = std::chrono::steady_clock::now();
      } catch (const std::exception&) {
        co_return;  // the read below reports the broken connection
      }
    }
  };
  auto read = [&]() -> net::asio::awaitable<proto::Envelope> {
    try {
      proto::Envelope m = co_await net::ReadFrame(impl.socket, net::kMaxFrameLimit);
      received = true;
      beat.cancel();
      co_return m;
    } catch (...) {
      received = true;
      beat.cancel();
      throw;
    }
  };
  try {
    net::asio::co_spawn(impl.io, heartbeats(), net::asio::detached);
    return impl.Run(read());
  } catch (const net::ProtocolError& e) {
    if (e.kind() == net::ProtocolError::Kind::kEof)
      throw Error("the master at " + impl_->master + " closed the connection");
    throw Error("bad message from the master at " + impl_->master + ": " + e.what());
  } catch (const std::exception& e) {
    throw Error("lost the connection to the master at " + impl_->master + ": " + e.what());
  }
}

proto::Envelope FarmConnection::ReceiveOrThrow() {
  proto::Envelope m = Receive();
  if (m.has_error()) throw Error("the master says: " + m.error().message());
  return m;
}

}  // namespace zc::client
