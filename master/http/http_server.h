// The master's web interface (docs/live.md): `zerocast-master --http HOST:PORT`. HTTP/1.1 and
// WebSocket over Boost.Beast on the master's io_context, on a strand of its own.
//
//   GET /?token=T   logs a browser in (LoginGate) and redirects to /
//   GET /           the page (page.h)                 GET /metrics  Prometheus text
//   GET /api/workers|jobs|volumes  the CLI's --json   GET /ws       the live socket
//
// Everything but the login answers 401 without the session cookie (or the farm's secret as a
// bearer token); requests are bounded in size, connections in number, idle ones time out.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <set>
#include <string>

#include "common/net/address.h"
#include "common/net/asio.h"
#include "master/http/live_events.h"
#include "master/http/login_gate.h"
#include "master/http/metrics.h"

namespace zc::master::http {

struct HttpOptions {
  net::HostPort listen;
  std::string bearer_secret;  // the farm's --token-file secret; empty: cookies only
  size_t max_connections = 32;
  uint32_t max_request_bytes = 16 * 1024;  // headers and body, each
  std::chrono::seconds idle_timeout{30};
};

class LiveSocket;
struct HttpReply;  // http_server.cpp

class HttpServer : public LiveObserver {
 public:
  HttpServer(net::asio::io_context& io, HttpOptions options, MasterAccess master);
  ~HttpServer() override;
  // Binds and starts accepting; throws zc::Error when the address cannot be used.
  void Start();
  net::tcp::endpoint endpoint() const;
  // http://HOST:PORT/?token=... with the current one-time login token.
  std::string LoginUrl() const;
  net::asio::any_io_executor executor() const;
  void Stop();  // on executor()

  void OnFrameFinished(const FrameFinished& frame) override;
  void OnTileAfterJobEnded(const std::string& worker) override;

 private:
  net::asio::awaitable<void> AcceptLoop();
  net::asio::awaitable<void> Serve(net::tcp::socket socket);
  net::asio::awaitable<HttpReply> Respond(const std::string& target, const std::string& cookie,
                                          const std::string& authorization);
  bool OriginMatches(const std::string& origin, const std::string& host) const;

  net::asio::strand<net::asio::io_context::executor_type> strand_;
  HttpOptions options_;
  MasterAccess master_;
  LoginGate gate_;
  FrameStats frames_;
  net::tcp::acceptor acceptor_;
  size_t connections_ = 0;
  std::set<std::weak_ptr<LiveSocket>, std::owner_less<std::weak_ptr<LiveSocket>>> sockets_;
  bool stopping_ = false;
};

}  // namespace zc::master::http
