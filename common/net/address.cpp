#include "common/net/address.h"

#include <cctype>

#include "common/util/check.h"

namespace zc::net {
namespace {

[[noreturn]] void Refuse(std::string_view what, std::string_view text, const std::string& why) {
  throw Error(std::string(what) + ": '" + std::string(text) + "' is not HOST:PORT: " + why);
}

bool IsHostNameChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_';
}

}  // namespace

std::string HostPort::ToString() const {
  const bool v6 = host.find(':') != std::string::npos;
  return (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

HostPort ParseHostPort(std::string_view text, std::string_view what) {
  std::string_view host, port;
  if (!text.empty() && text.front() == '[') {
    const size_t close = text.find(']');
    if (close == std::string_view::npos) Refuse(what, text, "missing ']' after the IPv6 address");
    host = text.substr(1, close - 1);
    const std::string_view rest = text.substr(close + 1);
    if (rest.empty() || rest.front() != ':') {
      Refuse(what, text, "expected ':PORT' after ']'");
    }
    port = rest.substr(1);
    error_code ec;
    asio::ip::make_address_v6(std::string(host), ec);
    if (host.empty() || ec)
      Refuse(what, text, "'" + std::string(host) + "' is not an IPv6 address");
  } else {
    const size_t colon = text.rfind(':');
    if (colon == std::string_view::npos) Refuse(what, text, "missing ':PORT'");
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (host.find(':') != std::string_view::npos) {
      Refuse(what, text, "write IPv6 addresses in brackets, e.g. [::1]:7000");
    }
    if (host.empty()) {
      Refuse(what, text, "missing host (0.0.0.0:PORT listens on every interface)");
    }
    for (const char c : host) {
      if (!IsHostNameChar(c)) {
        Refuse(what, text, "'" + std::string(host) + "' is not a host name or address");
      }
    }
  }
  if (port.empty()) Refuse(what, text, "missing port number after ':'");
  unsigned long value = 0;
  for (const char c : port) {
    if (!std::isdigit(static_cast<unsigned char>(c)) || port.size() > 5) {
      Refuse(what, text, "port '" + std::string(port) + "' is not a number 0-65535");
    }
    value = value * 10 + static_cast<unsigned long>(c - '0');
  }
  if (value > 65535) Refuse(what, text, "port " + std::string(port) + " is above 65535");
  return HostPort{std::string(host), static_cast<uint16_t>(value)};
}

std::string FormatEndpoint(const tcp::endpoint& endpoint) {
  const asio::ip::address address = endpoint.address();
  const std::string host = address.to_string();
  return (address.is_v6() ? "[" + host + "]" : host) + ":" + std::to_string(endpoint.port());
}

tcp::acceptor Listen(const asio::any_io_executor& executor, const HostPort& address) {
  tcp::resolver resolver(executor);
  error_code ec;
  const auto endpoints =
      resolver.resolve(address.host, std::to_string(address.port),
                       tcp::resolver::passive | tcp::resolver::numeric_service, ec);
  if (ec) throw Error("cannot listen on " + address.ToString() + ": " + ec.message());
  std::string last_error = "the host has no addresses";
  for (const auto& entry : endpoints) {
    tcp::acceptor acceptor(executor);
    const tcp::endpoint endpoint = entry.endpoint();
    acceptor.open(endpoint.protocol(), ec);
    if (!ec) acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
    if (!ec) acceptor.bind(endpoint, ec);
    if (!ec) acceptor.listen(asio::socket_base::max_listen_connections, ec);
    if (!ec) return acceptor;
    last_error = FormatEndpoint(endpoint) + ": " + ec.message();
  }
  throw Error("cannot listen on " + address.ToString() + ": " + last_error);
}

asio::awaitable<tcp::socket> Connect(const HostPort& address) {
  const auto executor = co_await asio::this_coro::executor;
  tcp::resolver resolver(executor);
  error_code ec;
  const auto endpoints = co_await resolver.async_resolve(
      address.host, std::to_string(address.port), tcp::resolver::numeric_service,
      asio::redirect_error(asio::use_awaitable, ec));
  if (ec) throw Error("cannot resolve " + address.ToString() + ": " + ec.message());
  tcp::socket socket(executor);
  co_await asio::async_connect(socket, endpoints, asio::redirect_error(asio::use_awaitable, ec));
  if (ec) throw Error("cannot connect to " + address.ToString() + ": " + ec.message());
  // Small request/response messages: without this, a message written right after another
  // waits for the peer's delayed ACK (Nagle), 40 ms on Linux.
  socket.set_option(tcp::no_delay(true), ec);
  co_return socket;
}

}  // namespace zc::net
