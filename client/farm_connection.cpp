#include "client/farm_connection.h"

#include <pwd.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>

#include "common/net/address.h"
#include "common/net/asio.h"
#include "common/net/auth.h"
#include "common/net/blocking.h"
#include "common/net/framing.h"
#include "common/net/handshake.h"
#include "common/net/messages.h"
#include "common/util/check.h"

namespace zc::client {
namespace {

// Who submits, as `zerocast jobs` names them: user@host.
std::string SubmitterName() {
  const char* user = std::getenv("USER");
  std::string name = user && *user ? user : "";
  if (name.empty())
    if (const passwd* pw = ::getpwuid(::getuid())) name = pw->pw_name;
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  return (name.empty() ? "uid" + std::to_string(::getuid()) : name) + "@" + host;
}

}  // namespace

struct FarmConnection::Impl {
  net::asio::io_context io;
  net::tcp::socket socket{io};
  std::string master;
  // When the client last said something: heartbeats are due 2 s after it, however much the
  // master sends meanwhile (progress every 100 ms must not keep the client silent).
  std::chrono::steady_clock::time_point last_sent = std::chrono::steady_clock::now();
};

FarmConnection::FarmConnection(const std::string& master, const std::string& token_file)
    : impl_(std::make_unique<Impl>()) {
  impl_->master = master;
  const char* env_master = std::getenv("ZEROCAST_MASTER");
  const net::HostPort address = net::ParseMasterAddress(
      master, env_master && master == env_master ? "ZEROCAST_MASTER" : "--master");
  net::JoinOptions join;
  join.secret = token_file.empty() ? std::string() : net::ReadTokenFile(token_file);
  join.role = proto::ROLE_CLIENT;
  join.name = SubmitterName();
  join.hello.emplace();
  try {
    impl_->socket = net::RunBlocking(impl_->io, net::Connect(address));
  } catch (const std::exception& e) {
    throw Error("cannot reach the master at " + master + ": " + e.what());
  }
  try {
    net::RunBlocking(impl_->io, net::JoinServer(impl_->socket, join));
  } catch (const net::HandshakeRefused& e) {
    throw Error("the master at " + master + " refused the token" +
                (std::string(e.what()).empty() ? std::string() : ": " + std::string(e.what())));
  } catch (const net::ServerUnproven& e) {
    throw Error("not trusting the master at " + master + ": " + e.what());
  } catch (const net::ProtocolError& e) {
    throw Error("lost the connection to the master at " + master + ": " + e.what());
  } catch (const Error& e) {
    throw Error("the master at " + master + " does not speak the farm protocol: " + e.what());
  }
  impl_->last_sent = std::chrono::steady_clock::now();
}

FarmConnection::~FarmConnection() = default;

void FarmConnection::Send(const proto::Envelope& m) {
  try {
    net::RunBlocking(impl_->io, net::WriteFrame(impl_->socket, m));
    impl_->last_sent = std::chrono::steady_clock::now();
  } catch (const std::exception& e) {
    throw Error("lost the connection to the master at " + impl_->master + ": " + e.what());
  }
}

proto::Envelope FarmConnection::Receive(Deadline deadline) {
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
  // A deadline is RunBlocking's timeout: it closes the socket (not used again) and throws.
  std::chrono::milliseconds timeout{0};
  if (deadline != Deadline::max()) {
    const auto left = deadline - std::chrono::steady_clock::now();
    timeout = std::max(std::chrono::milliseconds(1),
                       std::chrono::duration_cast<std::chrono::milliseconds>(left));
  }
  try {
    net::asio::co_spawn(impl.io, heartbeats(), net::asio::detached);
    return net::RunBlocking(impl.io, read(), timeout, &impl.socket);
  } catch (const net::Timeout&) {
    throw TimedOut("timed out waiting for the master at " + impl_->master);
  } catch (const net::ProtocolError& e) {
    if (e.kind() == net::ProtocolError::Kind::kEof)
      throw Error("the master at " + impl_->master + " closed the connection");
    throw Error("bad message from the master at " + impl_->master + ": " + e.what());
  } catch (const std::exception& e) {
    throw Error("lost the connection to the master at " + impl_->master + ": " + e.what());
  }
}

proto::Envelope FarmConnection::ReceiveOrThrow(Deadline deadline) {
  proto::Envelope m = Receive(deadline);
  if (m.has_error()) throw Error("the master says: " + m.error().message());
  return m;
}

}  // namespace zc::client
