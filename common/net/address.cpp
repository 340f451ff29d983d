#include "common/net/address.h"

#include <cctype>
#include <optional>

#include "common/util/check.h"

namespace zc::net {
namespace {

[[noreturn]] void Refuse(std::string_view what, std::string_view text, std::string_view form,
                         const std::string& why) {
  throw Error(std::string(what) + ": '" + std::string(text) + "' is not " + std::string(form) +
              ": " + why);
}

bool IsHostNameChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_';
}

// `text` is the address, `original` what the user wrote (for errors); without a port
// `default_port` applies, or the address is refused when there is none.
HostPort ParseAddress(std::string_view text, std::string_view original, std::string_view what,
                      std::optional<uint16_t> default_port, std::string_view form) {
  const auto refuse = [&](const std::string& why) { Refuse(what, original, form, why); };
  std::string_view host, port;
  bool has_port = true;
  if (!text.empty() && text.front() == '[') {
    const size_t close = text.find(']');
    if (close == std::string_view::npos) refuse("missing ']' after the IPv6 address");
    host = text.substr(1, close - 1);
    const std::string_view rest = text.substr(close + 1);
    if (rest.empty() && default_port) {
      has_port = false;
    } else if (rest.empty() || rest.front() != ':') {
      refuse("expected ':PORT' after ']'");
    } else {
      port = rest.substr(1);
    }
    error_code ec;
    asio::ip::make_address_v6(std::string(host), ec);
    if (host.empty() || ec) refuse("'" + std::string(host) + "' is not an IPv6 address");
  } else {
    const size_t colon = text.rfind(':');
    if (colon == std::string_view::npos) {
      if (!default_port) refuse("missing ':PORT'");
      host = text;
      has_port = false;
    } else {
      host = text.substr(0, colon);
      port = text.substr(colon + 1);
    }
    if (host.find(':') != std::string_view::npos) {
      refuse("write IPv6 addresses in brackets, e.g. [::1]:7000");
    }
    if (host.empty()) {
      refuse("missing host (0.0.0.0:PORT listens on every interface)");
    }
    for (const char c : host) {
      if (!IsHostNameChar(c)) {
        refuse("'" + std::string(host) + "' is not a host name or address");
      }
    }
  }
  if (!has_port) return HostPort{std::string(host), *default_port};
  if (port.empty()) refuse("missing port number after ':'");
  unsigned long value = 0;
  for (const char c : port) {
    if (!std::isdigit(static_cast<unsigned char>(c)) || port.size() > 5) {
      refuse("port '" + std::string(port) + "' is not a number 0-65535");
    }
    value = value * 10 + static_cast<unsigned long>(c - '0');
  }
  if (value > 65535) refuse("port " + std::string(port) + " is above 65535");
  return HostPort{std::string(host), static_cast<uint16_t>(value)};
}

}  // namespace

std::string HostPort::ToString() const {
  const bool v6 = host.find(':') != std::string::npos;
  return (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

HostPort ParseHostPort(std::string_view text, std::string_view what) {
  return ParseAddress(text, text, what, std::nullopt, "HOST:PORT");
}

HostPort ParseMasterAddress(std::string_view text, std::string_view what) {
  constexpr std::string_view kForm = "[zc://]HOST[:PORT]";
  std::string_view rest = text;
  constexpr std::string_view kScheme = "zc://";
  if (rest.substr(0, kScheme.size()) == kScheme) {
    rest.remove_prefix(kScheme.size());
    if (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
  } else if (const size_t scheme = rest.find("://"); scheme != std::string_view::npos) {
    Refuse(
        what, text, kForm,
        "unknown scheme '" + std::string(rest.substr(0, scheme + 3)) + "' (the master's is zc://)");
  }
  return ParseAddress(rest, text, what, kDefaultMasterPort, kForm);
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
