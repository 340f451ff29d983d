#include "master/http/http_server.h"

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cstdio>

#include "common/util/check.h"
#include "common/util/log.h"
#include "master/http/live_socket.h"
#include "master/http/on_executor.h"
#include "master/http/page.h"

namespace zc::master::http {

namespace asio = net::asio;
namespace beast = boost::beast;
namespace bhttp = beast::http;
using net::error_code;
using net::tcp;

struct HttpReply {
  bhttp::status status = bhttp::status::ok;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
  std::string location, set_cookie;
};

namespace {

// The query parameter `name` of a request target, undecoded (a token is hex).
std::string QueryParameter(const std::string& target, const std::string& name) {
  const size_t q = target.find('?');
  if (q == std::string::npos) return "";
  std::string_view query = std::string_view(target).substr(q + 1);
  while (!query.empty()) {
    const size_t end = query.find('&');
    const std::string_view pair = query.substr(0, end);
    if (pair.substr(0, name.size() + 1) == name + "=")
      return std::string(pair.substr(name.size() + 1));
    if (end == std::string_view::npos) break;
    query.remove_prefix(end + 1);
  }
  return "";
}

std::string PathOf(const std::string& target) {
  return target.substr(0, target.find('?'));
}

HttpReply Unauthorized() {
  return {bhttp::status::unauthorized, "text/plain; charset=utf-8",
          "401: log in with the URL zerocast-master printed (http://HOST:PORT/?token=...); each "
          "token works once, and the master prints the next one when it is used\n",
          "", ""};
}

}  // namespace

HttpServer::HttpServer(asio::io_context& io, HttpOptions options, MasterAccess master)
    : strand_(asio::make_strand(io)),
      options_(std::move(options)),
      master_(std::move(master)),
      gate_(options_.bearer_secret),
      acceptor_(strand_) {}

HttpServer::~HttpServer() = default;

void HttpServer::Start() {
  acceptor_ = net::Listen(strand_, options_.listen);
  asio::co_spawn(strand_, AcceptLoop(), asio::detached);
}

tcp::endpoint HttpServer::endpoint() const {
  return acceptor_.local_endpoint();
}

asio::any_io_executor HttpServer::executor() const {
  return strand_;
}

std::string HttpServer::LoginUrl() const {
  tcp::endpoint ep = endpoint();
  if (ep.address().is_unspecified())
    ep.address(ep.protocol() == tcp::v6() ? asio::ip::address(asio::ip::address_v6::loopback())
                                          : asio::ip::address(asio::ip::address_v4::loopback()));
  return "http://" + net::FormatEndpoint(ep) + "/?token=" + gate_.login_token();
}

void HttpServer::Stop() {
  stopping_ = true;
  error_code ec;
  acceptor_.close(ec);
  for (const auto& weak : sockets_)
    if (auto s = weak.lock()) s->Close();
}

void HttpServer::OnFrameFinished(const FrameFinished& frame) {
  asio::post(strand_, [this, frame] { frames_.Add(frame); });
}

void HttpServer::OnTileAfterJobEnded(const std::string& worker) {
  asio::post(strand_, [this, worker] { frames_.AddTileAfterJobEnded(worker); });
}

asio::awaitable<void> HttpServer::AcceptLoop() {
  while (!stopping_) {
    error_code ec;
    tcp::socket socket =
        co_await acceptor_.async_accept(strand_, asio::redirect_error(asio::use_awaitable, ec));
    if (ec) {
      if (stopping_) co_return;
      continue;
    }
    if (connections_ >= options_.max_connections) {
      // Over the limit: a short answer and the door, before anything is read.
      static const std::string kBusy =
          "HTTP/1.1 503 Service Unavailable\r\nContent-Length: 0\r\nConnection: close\r\n\r\n";
      asio::write(socket, asio::buffer(kBusy), ec);
      socket.close(ec);
      continue;
    }
    asio::co_spawn(strand_, Serve(std::move(socket)), asio::detached);
  }
}

bool HttpServer::OriginMatches(const std::string& origin, const std::string& host) const {
  return !host.empty() && origin == "http://" + host;
}

asio::awaitable<void> HttpServer::Serve(tcp::socket socket) {
  ++connections_;
  struct Release {
    size_t& n;
    ~Release() { --n; }
  } release{connections_};
  beast::tcp_stream stream(std::move(socket));
  beast::flat_buffer buffer;
  while (!stopping_) {
    bhttp::request_parser<bhttp::string_body> parser;
    parser.header_limit(options_.max_request_bytes);
    parser.body_limit(options_.max_request_bytes);
    stream.expires_after(options_.idle_timeout);
    error_code ec;
    co_await bhttp::async_read(stream, buffer, parser,
                               asio::redirect_error(asio::use_awaitable, ec));
    if (ec == bhttp::error::header_limit || ec == bhttp::error::body_limit ||
        ec == bhttp::error::buffer_overflow) {
      bhttp::response<bhttp::string_body> too_large{bhttp::status::payload_too_large, 11};
      too_large.set(bhttp::field::connection, "close");
      too_large.body() = "413: a request is at most " + std::to_string(options_.max_request_bytes) +
                         " bytes of headers and body\n";
      too_large.prepare_payload();
      co_await bhttp::async_write(stream, too_large, asio::redirect_error(asio::use_awaitable, ec));
      break;
    }
    if (ec) break;
    bhttp::request<bhttp::string_body> request = parser.release();
    const std::string target(request.target());
    const std::string cookie(request[bhttp::field::cookie]);
    const std::string authorization(request[bhttp::field::authorization]);

    if (beast::websocket::is_upgrade(request) && PathOf(target) == "/ws") {
      const std::string origin(request[bhttp::field::origin]), host(request[bhttp::field::host]);
      if (!gate_.Admits(cookie, "") || !OriginMatches(origin, host)) {
        bhttp::response<bhttp::string_body> refused{bhttp::status::unauthorized, 11};
        refused.set(bhttp::field::connection, "close");
        refused.body() = gate_.Admits(cookie, "")
                             ? "401: the WebSocket's Origin is not this server's\n"
                             : Unauthorized().body;
        refused.prepare_payload();
        co_await bhttp::async_write(stream, refused, asio::redirect_error(asio::use_awaitable, ec));
        break;
      }
      LiveSocket::Stream ws(std::move(stream));
      co_await ws.async_accept(request, asio::redirect_error(asio::use_awaitable, ec));
      if (ec) break;
      auto live = std::make_shared<LiveSocket>(std::move(ws), master_);
      sockets_.insert(live);
      co_await live->Run();
      sockets_.erase(live);
      co_return;
    }

    HttpReply reply;
    if (request.method() != bhttp::verb::get && request.method() != bhttp::verb::head) {
      reply = {bhttp::status::method_not_allowed, "text/plain; charset=utf-8",
               "405: this server answers GET only\n", "", ""};
    } else {
      reply = co_await Respond(target, cookie, authorization);
    }
    bhttp::response<bhttp::string_body> response{reply.status, request.version()};
    response.set(bhttp::field::server, "zerocast-master");
    response.set(bhttp::field::content_type, reply.content_type);
    response.set(bhttp::field::cache_control, "no-store");
    response.set("X-Content-Type-Options", "nosniff");
    response.set("X-Frame-Options", "DENY");
    if (!reply.location.empty()) response.set(bhttp::field::location, reply.location);
    if (!reply.set_cookie.empty()) response.set(bhttp::field::set_cookie, reply.set_cookie);
    response.body() = request.method() == bhttp::verb::head ? "" : std::move(reply.body);
    response.keep_alive(request.keep_alive());
    response.prepare_payload();
    co_await bhttp::async_write(stream, response, asio::redirect_error(asio::use_awaitable, ec));
    if (ec || !response.keep_alive()) break;
  }
  error_code ignored;
  stream.socket().shutdown(tcp::socket::shutdown_both, ignored);
}

asio::awaitable<HttpReply> HttpServer::Respond(const std::string& target, const std::string& cookie,
                                               const std::string& authorization) {
  const std::string path = PathOf(target);
  const std::string token = QueryParameter(target, "token");
  if (path == "/" && !token.empty()) {
    if (auto session = gate_.Redeem(token)) {
      log::Info("web login used; the next one: {}", LoginUrl());
      co_return HttpReply{bhttp::status::see_other, "text/plain; charset=utf-8", "logged in\n", "/",
                          *session};
    }
    co_return Unauthorized();
  }
  if (!gate_.Admits(cookie, authorization)) co_return Unauthorized();
  if (path == "/")
    co_return HttpReply{bhttp::status::ok, "text/html; charset=utf-8", std::string(PageHtml()), "",
                        ""};
  const std::pair<const char*, proto::ListWhat> listings[] = {
      {"/api/workers", proto::LIST_WORKERS},
      {"/api/jobs", proto::LIST_JOBS},
      {"/api/volumes", proto::LIST_VOLUMES}};
  for (const auto& [name, what] : listings)
    if (path == name) {
      const std::string json = co_await OnExecutor(
          master_.executor, [this, what = what] { return master_.listing(what).dump(); });
      co_return HttpReply{bhttp::status::ok, "application/json", json + "\n", "", ""};
    }
  if (path == "/metrics") {
    auto [workers, jobs] = co_await OnExecutor(master_.executor, [this] {
      return std::pair(master_.listing(proto::LIST_WORKERS), master_.listing(proto::LIST_JOBS));
    });
    co_return HttpReply{bhttp::status::ok, "text/plain; version=0.0.4; charset=utf-8",
                        PrometheusText(workers, jobs, frames_), "", ""};
  }
  co_return HttpReply{bhttp::status::not_found, "text/plain; charset=utf-8",
                      "404: no " + path +
                          " here (/, /api/workers, /api/jobs, /api/volumes, "
                          "/metrics, /ws)\n",
                      "", ""};
}

}  // namespace zc::master::http
