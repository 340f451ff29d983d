// The master's web interface (docs/live.md) with the real programs: zerocast-master --http on
// loopback, workers, and a Beast client speaking HTTP and WebSocket over TCP.
#include <sys/socket.h>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <cstring>
#include <set>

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

// A page's WebSocket, from the client side: Beast over loopback, reads time out after 30 s.
class LiveClient {
 public:
  LiveClient(uint16_t port, const std::string& cookie, const std::string& origin) : ws_(io_) {
    auto& socket = beast::get_lowest_layer(ws_).socket();
    socket.connect(tcp::endpoint(net::asio::ip::make_address("127.0.0.1"), port));
    timeval timeout{30, 0};
    ::setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    ws_.set_option(beast::websocket::stream_base::decorator(
        [cookie, origin](beast::websocket::request_type& r) {
          if (!cookie.empty()) r.set(bhttp::field::cookie, cookie);
          if (!origin.empty()) r.set(bhttp::field::origin, origin);
        }));
    net::error_code ec;
    ws_.handshake(handshake_, "127.0.0.1:" + std::to_string(port), "/ws", ec);
    open_ = !ec;
  }
  bool open() const { return open_; }
  const std::string& error() const { return error_; }
  void Send(const nlohmann::json& m) { SendText(m.dump()); }
  void SendText(const std::string& text) {
    ws_.text(true);
    net::error_code ec;
    ws_.write(net::asio::buffer(text), ec);
  }
  struct Message {
    bool binary = false;
    nlohmann::json json;
    uint32_t header[7] = {};
    std::vector<uint8_t> rgba;
  };
  // The next message; binary = false and a null json when the socket failed.
  Message Read() {
    Message m;
    beast::flat_buffer buffer;
    net::error_code ec;
    ws_.read(buffer, ec);
    if (ec) {
      m.json = nullptr;
      error_ = ec.message();
      return m;
    }
    const std::string bytes = beast::buffers_to_string(buffer.data());
    if (!ws_.got_binary()) {
      m.json = nlohmann::json::parse(bytes);
      return m;
    }
    m.binary = true;
    if (bytes.size() < sizeof m.header) return m;
    std::memcpy(m.header, bytes.data(), sizeof m.header);
    m.rgba.assign(bytes.begin() + sizeof m.header, bytes.end());
    return m;
  }

 private:
  net::asio::io_context io_;
  beast::websocket::stream<beast::tcp_stream> ws_;
  beast::websocket::response_type handshake_;
  bool open_ = false;
  std::string error_;
};

// An 8-bit image file's RGB bytes.
std::vector<uint8_t> PngRgb(const std::string& path, int* width, int* height) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  *width = in->spec().width;
  *height = in->spec().height;
  std::vector<uint8_t> px(static_cast<size_t>(*width) * *height * 3);
  in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data());
  return px;
}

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
  const auto bad = RunCmd(std::string(ZC_MASTER_PATH) + " --volumes " + P("vols") +
                          " --listen 127.0.0.1:0 --http 127.0.0.1:99999");
  EXPECT_EQ(bad.status, 1) << bad.out;
  EXPECT_NE(bad.out.find("--http"), std::string::npos) << bad.out;
}

TEST_F(FarmLive, BearerSecretAdmitsScriptsWhenTheFarmHasAToken) {
  WriteText(P("token"), "s3cret-farm-token\n");
  StartLiveMaster(P("token"));
  EXPECT_EQ(Get("/metrics", "", {{"Authorization", "Bearer s3cret-farm-token"}}).status, 200);
  EXPECT_EQ(Get("/metrics", "", {{"Authorization", "Bearer wrong"}}).status, 401);
}

TEST_F(FarmLive, TheLiveSocketChecksTheCookieAndTheOrigin) {
  StartLiveMaster();
  const std::string cookie = LogIn();
  const std::string origin = "http://" + Host();
  EXPECT_FALSE(LiveClient(http_port_, "", origin).open());
  EXPECT_FALSE(
      LiveClient(http_port_, cookie, "http://evil.example:" + std::to_string(http_port_)).open());
  const auto upgrade = [&](const std::string& with_origin) {
    return Get("/ws", cookie,
               {{"Upgrade", "websocket"},
                {"Connection", "Upgrade"},
                {"Sec-WebSocket-Key", "dGhlIHNhbXBsZSBub25jZQ=="},
                {"Sec-WebSocket-Version", "13"},
                {"Origin", with_origin}});
  };
  EXPECT_EQ(upgrade("http://evil.example").status, 401);
  EXPECT_FALSE(LiveClient(http_port_, cookie, "").open());
  LiveClient page(http_port_, cookie, origin);
  ASSERT_TRUE(page.open());
  const auto state = page.Read();  // the farm's state comes at once
  ASSERT_FALSE(state.binary);
  EXPECT_EQ(state.json.at("type"), "state");
  EXPECT_TRUE(state.json.at("workers").contains("workers"));
  EXPECT_TRUE(state.json.at("volumes").contains("volumes"));
  page.Send({{"type", "camera"}, {"seq", 1}, {"camera", {{"volume", "phantom"}, {"zoom", -1}}}});
  for (int i = 0; i < 10; ++i) {
    const auto m = page.Read();
    ASSERT_FALSE(m.json.is_null()) << "socket closed";
    if (m.json.value("type", "") != "error") continue;
    EXPECT_NE(m.json.at("message").get<std::string>().find("zoom"), std::string::npos) << m.json;
    return;
  }
  ADD_FAILURE() << "no error for a bad camera";
}

TEST_F(FarmLive, BadMessagesOnTheLiveSocketAreAnsweredOrCloseIt) {
  StartLiveMaster();
  const std::string cookie = LogIn();
  LiveClient page(http_port_, cookie, "http://" + Host());
  ASSERT_TRUE(page.open());
  const auto next_error = [&] {
    for (int i = 0; i < 10; ++i) {
      const auto m = page.Read();
      if (m.json.is_null() && !m.binary) return std::string("closed");
      if (!m.binary && m.json.value("type", "") == "error") return m.json.value("message", "");
    }
    return std::string("no error");
  };
  page.SendText("not json");
  EXPECT_NE(next_error().find("JSON object"), std::string::npos);
  page.SendText(R"({"type": "fly"})");
  EXPECT_NE(next_error().find("unknown message type"), std::string::npos);
  page.SendText(R"({"type": "camera", "camera": {"volume": "nothing-here"}})");
  EXPECT_NE(next_error().find("unknown volume"), std::string::npos);
  // A message over 64 KiB closes the socket; the master goes on serving.
  page.SendText(std::string(70 * 1024, ' '));
  EXPECT_EQ(next_error(), "closed");
  EXPECT_EQ(Get("/api/jobs", cookie).status, 200);
}

// A camera from the page renders on the farm: its tiles stream in, the whole frame follows,
// and the frame is `zerocast render` of that camera byte for byte. A newer camera makes an
// unfinished frame obsolete: it never arrives, and its job is gone from the master.
TEST_F(FarmLive, ACameraFromThePageRendersOnTheFarmAsZerocastRenderDoes) {
  StartLiveMaster();
  StartWorker("w1");
  StartWorker("w2");
  WaitForWorkers(2);
  const std::string cookie = LogIn();
  LiveClient page(http_port_, cookie, "http://" + Host());
  ASSERT_TRUE(page.open());
  const nlohmann::json camera = {{"volume", "phantom"}, {"azimuth", 30}, {"elevation", 10},
                                 {"zoom", 1.2},         {"width", 64},   {"height", 48},
                                 {"tf", "auto"}};
  nlohmann::json slow = camera;
  slow["width"] = slow["height"] = 2048;
  page.Send({{"type", "camera"}, {"seq", 1}, {"camera", slow}});
  page.Send({{"type", "camera"}, {"seq", 2}, {"camera", camera}});
  std::vector<uint8_t> composited(64 * 48 * 4, 0), frame;
  std::set<std::string> workers_named;
  size_t tiles = 0;
  bool done = false;
  for (int i = 0; i < 10000 && !done; ++i) {
    const auto m = page.Read();
    ASSERT_TRUE(m.binary || !m.json.is_null()) << "socket closed: " << page.error() << "\n"
                                               << ReadText(P("master.log"));
    if (!m.binary) {
      const std::string type = m.json.at("type");
      EXPECT_NE(type, "error") << m.json;
      if (type == "worker") workers_named.insert(m.json.at("name").get<std::string>());
      if (type == "frame") {
        EXPECT_EQ(m.json.at("seq"), 2) << m.json;
        done = true;
      }
      continue;
    }
    const auto* h = m.header;
    ASSERT_EQ(h[1], 2u) << "a tile of the obsolete camera's frame";
    ASSERT_EQ(m.rgba.size(), size_t{h[4]} * h[5] * 4);
    if (h[0] == 2) {
      ASSERT_EQ(h[4], 64u);
      ASSERT_EQ(h[5], 48u);
      frame = m.rgba;
      continue;
    }
    ++tiles;
    for (uint32_t y = 0; y < h[5]; ++y)
      std::memcpy(&composited[((h[3] + y) * 64 + h[2]) * 4], &m.rgba[y * h[4] * 4], h[4] * 4);
  }
  ASSERT_TRUE(done);
  EXPECT_GT(tiles, 0u);
  EXPECT_FALSE(workers_named.empty());
  ASSERT_EQ(frame.size(), composited.size());
  // The tiles composited on black are the frame (its background tiles are black).
  for (size_t i = 0; i < frame.size(); i += 4) {
    if (composited[i + 3] == 0) composited[i + 3] = 255;
  }
  EXPECT_EQ(composited, frame);
  ASSERT_EQ(
      LocalRender("local.png", "--azimuth 30 --elevation 10 --zoom 1.2 --size 64x48 --tf auto")
          .status,
      0);
  int w = 0, h = 0;
  const std::vector<uint8_t> local = PngRgb(P("local.png"), &w, &h);
  ASSERT_EQ(w, 64);
  ASSERT_EQ(h, 48);
  size_t differing = 0;
  for (size_t i = 0; i < local.size() / 3; ++i)
    for (int c = 0; c < 3; ++c) differing += local[3 * i + c] != frame[4 * i + c];
  EXPECT_EQ(differing, 0u);
  // The obsolete 2048² job was cancelled, not left to render.
  const auto jobs = nlohmann::json::parse(Get("/api/jobs", cookie).body);
  EXPECT_TRUE(jobs.at("jobs").empty()) << jobs;
}

}  // namespace
}  // namespace zc::test
