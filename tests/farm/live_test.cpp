// The master's web interface (docs/live.md) with the real programs: zerocast-master --http on
// loopback, workers, and a Beast client speaking HTTP and WebSocket over TCP.
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cstring>

#include "common/net/asio.h"
#include "tests/farm/farm_processes.h"

namespace zc::test {
namespace {

namespace beast = boost::beast;
namespace bhttp = beast::http;
using net::tcp;

struct HttpAnswer {
  int status = 0;
  std::string body, set_cookie, content_type;
};

class FarmLive : public FarmProcesses {
 protected:
  // Starts the master with --http on a free loopback port; the login URL it printed.
  std::string StartLiveMaster(const std::string& token_file = "") {
    StartMaster(token_file, {"--http", "127.0.0.1:0"});
    for (int i = 0; i < 200; ++i) {
      const std::string log = ReadText(P("master.log"));
      const auto at = log.find("Web interface: ");
      if (at != std::string::npos && log.find('\n', at) != std::string::npos) {
        login_url_ = log.substr(at + 15, log.find('\n', at) - at - 15);
        const auto port_at = login_url_.rfind(':');
        http_port_ = static_cast<uint16_t>(std::stoi(login_url_.substr(port_at + 1)));
        return login_url_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    ADD_FAILURE() << "no web interface: " << ReadText(P("master.log"));
    return "";
  }

  std::string Host() const { return "127.0.0.1:" + std::to_string(http_port_); }
  std::string LoginTarget() const { return login_url_.substr(login_url_.find("/?token=")); }

  HttpAnswer Get(const std::string& target, const std::string& cookie = "",
                 const std::vector<std::pair<std::string, std::string>>& headers = {}) {
    net::asio::io_context io;
    beast::tcp_stream stream(io);
    stream.connect(tcp::endpoint(net::asio::ip::make_address("127.0.0.1"), http_port_));
    bhttp::request<bhttp::empty_body> request{bhttp::verb::get, target, 11};
    request.set(bhttp::field::host, Host());
    if (!cookie.empty()) request.set(bhttp::field::cookie, cookie);
    for (const auto& [k, v] : headers) request.set(k, v);
    bhttp::write(stream, request);
    beast::flat_buffer buffer;
    bhttp::response<bhttp::string_body> response;
    net::error_code ec;
    bhttp::read(stream, buffer, response, ec);
    HttpAnswer a;
    if (ec) return a;
    a.status = static_cast<int>(response.result_int());
    a.body = response.body();
    a.set_cookie = std::string(response[bhttp::field::set_cookie]);
    a.content_type = std::string(response[bhttp::field::content_type]);
    return a;
  }

  // Logs in with the printed token: "zc_session=..." for a Cookie header.
  std::string LogIn() {
    const HttpAnswer a = Get(LoginTarget());
    EXPECT_EQ(a.status, 303) << a.body;
    return a.set_cookie.substr(0, a.set_cookie.find(';'));
  }

  std::string login_url_;
  uint16_t http_port_ = 0;
};

TEST_F(FarmLive, RequestsWithoutTheSessionGet401AndTheTokenWorksOnce) {
  StartLiveMaster();
  for (const char* target : {"/", "/api/workers", "/api/jobs", "/api/volumes", "/metrics"})
    EXPECT_EQ(Get(target).status, 401) << target;
  EXPECT_EQ(Get("/?token=" + std::string(64, '0')).status, 401);
  const HttpAnswer login = Get(LoginTarget());
  ASSERT_EQ(login.status, 303);
  EXPECT_NE(login.set_cookie.find("HttpOnly"), std::string::npos) << login.set_cookie;
  EXPECT_NE(login.set_cookie.find("SameSite=Strict"), std::string::npos) << login.set_cookie;
  const std::string cookie = login.set_cookie.substr(0, login.set_cookie.find(';'));
  EXPECT_EQ(Get(LoginTarget()).status, 401);  // spent
  EXPECT_EQ(Get("/api/workers", "zc_session=" + std::string(64, 'a')).status, 401);
  const HttpAnswer page = Get("/", cookie);
  EXPECT_EQ(page.status, 200);
  EXPECT_NE(page.content_type.find("text/html"), std::string::npos);
  EXPECT_NE(page.body.find("ZeroCast"), std::string::npos);
  EXPECT_EQ(Get("/nothing", cookie).status, 404);
  // The master printed the next token when this one was used, and it works.
  const std::string log = ReadText(P("master.log"));
  const auto at = log.find("the next one: ");
  ASSERT_NE(at, std::string::npos) << log;
  const std::string next = log.substr(at + 14, log.find('\n', at) - at - 14);
  EXPECT_EQ(Get(next.substr(next.find("/?token="))).status, 303);
}

TEST_F(FarmLive, ApiListingsAreTheCliJson) {
  StartLiveMaster();
  StartWorker("w1");
  WaitForWorkers(1);
  const std::string cookie = LogIn();
  const auto cli = [&](const std::string& what) {
    const auto r = RunCmd(std::string(ZC_CLI_PATH) + " " + what + " --json --master " + address_);
    EXPECT_EQ(r.status, 0) << r.out;
    return nlohmann::json::parse(r.out);
  };
  const HttpAnswer volumes = Get("/api/volumes", cookie);
  ASSERT_EQ(volumes.status, 200);
  EXPECT_EQ(volumes.content_type, "application/json");
  EXPECT_EQ(nlohmann::json::parse(volumes.body), cli("volumes"));
  EXPECT_EQ(nlohmann::json::parse(Get("/api/jobs", cookie).body), cli("jobs"));
  // Workers carry clocks (connected_seconds, the master's counters): compare what is stable.
  const auto web = nlohmann::json::parse(Get("/api/workers", cookie).body);
  const auto mine = cli("workers");
  ASSERT_EQ(web.at("workers").size(), 1u);
  ASSERT_EQ(mine.at("workers").size(), 1u);
  for (const auto& [key, value] : mine["workers"][0].items()) {
    ASSERT_TRUE(web["workers"][0].contains(key)) << key;
    if (!value.is_number_float()) {
      EXPECT_EQ(web["workers"][0][key], value) << key;
    }
  }
  EXPECT_EQ(web.at("master").size(), mine.at("master").size());
}

TEST_F(FarmLive, MetricsPassPromtoolAndCountTheFrames) {
  StartLiveMaster();
  StartWorker("w1");
  WaitForWorkers(1);
  const std::string cookie = LogIn();
  for (int i = 0; i < 2; ++i)
    ASSERT_EQ(FarmRender("m" + std::to_string(i) + ".png", "--size 48x40").status, 0);
  const HttpAnswer metrics = Get("/metrics", cookie);
  ASSERT_EQ(metrics.status, 200);
  EXPECT_NE(metrics.content_type.find("version=0.0.4"), std::string::npos);
  EXPECT_NE(metrics.body.find("zerocast_frames_total 2\n"), std::string::npos) << metrics.body;
  EXPECT_NE(metrics.body.find("zerocast_frame_seconds_count 2\n"), std::string::npos);
  EXPECT_NE(metrics.body.find("zerocast_worker_frames_total{worker=\"w1\"} 2\n"), std::string::npos)
      << metrics.body;
  EXPECT_NE(metrics.body.find("zerocast_worker_tiles_total{worker=\"w1\""), std::string::npos);
  EXPECT_NE(metrics.body.find("zerocast_workers 1\n"), std::string::npos);
  if (!fs::exists("/usr/bin/promtool"))
    GTEST_SKIP() << "promtool (Debian package prometheus, deploy/setup.sh) is not installed";
  WriteText(P("metrics.txt"), metrics.body);
  const auto check = RunCmd("/usr/bin/promtool check metrics < " + P("metrics.txt"));
  EXPECT_EQ(check.status, 0) << check.out << metrics.body;
}

TEST_F(FarmLive, RequestsAndConnectionsAreBounded) {
  StartLiveMaster();
  const std::string cookie = LogIn();
  const HttpAnswer huge = Get("/api/jobs", cookie, {{"X-Padding", std::string(20000, 'x')}});
  EXPECT_EQ(huge.status, 413);
  // 32 open connections are the limit; the 33rd is turned away with 503.
  net::asio::io_context io;
  std::vector<std::unique_ptr<tcp::socket>> held;
  for (int i = 0; i < 32; ++i) {
    held.push_back(std::make_unique<tcp::socket>(io));
    held.back()->connect(tcp::endpoint(net::asio::ip::make_address("127.0.0.1"), http_port_));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(Get("/api/jobs", cookie).status, 503);
  held.clear();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(Get("/api/jobs", cookie).status, 200);
}

TEST_F(FarmLive, NonLoopbackWebInterfaceNeedsAToken) {
  const auto r = RunCmd(std::string(ZC_MASTER_PATH) + " --volumes " + P("vols") +
                        " --listen 127.0.0.1:0 --http 0.0.0.0:0");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--http"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("loopback"), std::string::npos) << r.out;
}

TEST_F(FarmLive, BearerSecretAdmitsScriptsWhenTheFarmHasAToken) {
  WriteText(P("token"), "s3cret-farm-token\n");
  StartLiveMaster(P("token"));
  EXPECT_EQ(Get("/metrics", "", {{"Authorization", "Bearer s3cret-farm-token"}}).status, 200);
  EXPECT_EQ(Get("/metrics", "", {{"Authorization", "Bearer wrong"}}).status, 401);
}

}  // namespace
}  // namespace zc::test
