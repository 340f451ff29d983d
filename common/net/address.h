// HOST:PORT as the command line spells it (--listen, --master, --peers), and the sockets it
// names.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "common/net/asio.h"

namespace zc::net {

struct HostPort {
  std::string host;   // a host name, an IPv4 literal, or an IPv6 literal without brackets
  uint16_t port = 0;  // 0 = any free port (for listening)
  std::string ToString() const;  // "host:port", IPv6 in brackets
};

// "127.0.0.1:7000", "localhost:7000", "[::1]:7000", "host:0". Throws zc::Error naming `what`
// (the flag) and the text: missing port, port out of 0-65535, empty host, an unbracketed IPv6
// address, characters no host name has.
HostPort ParseHostPort(std::string_view text, std::string_view what = "address");

// The port a master listens on when an address names none (docs/farm.md, the systemd units and
// the Slurm script rely on it).
inline constexpr uint16_t kDefaultMasterPort = 17711;

// A master's address as users write it (--master, --listen, ZEROCAST_MASTER): what
// ParseHostPort reads, optionally in the form the master prints ("zc://127.0.0.1:17711",
// a trailing '/' allowed), and HOST alone for kDefaultMasterPort ("render-01", "[::1]",
// "zc://render-01"). Throws zc::Error naming `what` and the text, as ParseHostPort does, and
// for another scheme ("http://...").
HostPort ParseMasterAddress(std::string_view text, std::string_view what);

std::string FormatEndpoint(const tcp::endpoint& endpoint);  // "1.2.3.4:7000", "[::1]:7000"

// An acceptor bound (SO_REUSEADDR) and listening on the first address the host resolves to
// that accepts the bind. Throws zc::Error naming the address.
tcp::acceptor Listen(const asio::any_io_executor& executor, const HostPort& address);

// Resolves and connects, trying each address in turn; the socket has TCP_NODELAY. Throws
// zc::Error naming the address.
asio::awaitable<tcp::socket> Connect(const HostPort& address);

}  // namespace zc::net
