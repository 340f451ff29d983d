#include "client/farm_connection.h"

#include <future>

#include "common/net/address.h"
#include "common/net/asio.h"
#include "common/net/auth.h"
#include "common/net/framing.h"
#include "common/util/check.h"

namespace zc::client {

struct FarmConnection::Impl {
  net::asio::io_context io;
  net::tcp::socket socket{io};
  std::string master;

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
  const net::HostPort hp = net::ParseHostPort(master, "--master");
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
  } catch (const std::exception& e) {
    throw Error("lost the connection to the master at " + impl_->master + ": " + e.what());
  }
}

proto::Envelope FarmConnection::Receive() {
  try {
    return impl_->Run(net::ReadFrame(impl_->socket, net::kMaxFrameLimit));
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
