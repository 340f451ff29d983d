// zerocast-master --listen [zc://]HOST[:PORT] --volumes DIR [--token-file F] [--http HOST:PORT]
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include "common/net/auth.h"
#include "common/util/check.h"
#include "common/util/log.h"
#include "common/util/memory.h"
#include "master/http/http_server.h"
#include "master/io_threads.h"
#include "master/master.h"

namespace {

bool IsLoopback(const std::string& host) {
  if (host == "localhost") return true;
  zc::net::error_code ec;
  const auto address = zc::net::asio::ip::make_address(host, ec);
  return !ec && address.is_loopback();
}

}  // namespace

// One long function: the flag table, read top to bottom like --help, then the start-up it asks for.
int main(int argc, char** argv) {
  zc::KeepLargeBlocksInHeap();
  CLI::App app{"ZeroCast master: serves compressed volumes and a tile pool to workers and clients"};
  app.set_version_flag("--version", std::string("zerocast-master ") + ZC_VERSION);
  std::string listen = "127.0.0.1:" + std::to_string(zc::net::kDefaultMasterPort), volumes,
              token_file;
  app.add_option("--listen", listen,
                 "HOST[:PORT] to listen on (default port " +
                     std::to_string(zc::net::kDefaultMasterPort) + "; port 0 = any free port)")
      ->capture_default_str();
  app.add_option("--volumes", volumes, "directory of .zcv files to serve")->required();
  app.add_option("--token-file", token_file, "shared secret; without it only loopback is allowed");
  int credits = 8;
  app.add_option("--credits", credits, "tiles in flight per worker thread")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  int refill = 0;
  app.add_option("--refill", refill,
                 "a busy worker gets new tiles this many at a time (0 = half its window)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1 << 20));
  double peer_timeout = 10;
  app.add_option("--peer-timeout", peer_timeout,
                 "seconds of silence after which a worker or client is dropped")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 3600.0));
  int tail = zc::master::MasterOptions{}.tail_credits;
  app.add_option(
         "--tail", tail,
         "near the end of the pool a worker holds at most max(this, tiles left per "
         "thread) tiles per thread (0 = full windows to the end; 1 lets a frame end with the "
         "shallowest queues)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  std::string io_threads_text = "auto";
  app.add_option("--io-threads", io_threads_text,
                 "threads for the network (reading, parsing, writing connections), 1..64 or "
                 "auto (half the host's hardware threads, 1 to 4); the scheduling stays on one")
      ->capture_default_str();
  std::string log_level = "info";
  app.add_option("--log-level", log_level,
                 std::string("what the log on stderr shows: ") + zc::log::kLevelNames)
      ->capture_default_str();
  bool steal = false;
  app.add_flag("--steal", steal,
               "at the end of a frame a worker about to run dry takes queued tiles from deeper "
               "queues (their holders drop them) before it gets duplicates");
  std::string http_listen;
  app.add_option("--http", http_listen,
                 "HOST:PORT of the web interface (docs/live.md; port 0 = any free port); off "
                 "unless given, loopback only without --token-file");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    zc::log::Init("zerocast-master", log_level);
    const unsigned hardware_threads = std::thread::hardware_concurrency();
    const auto io_choice = zc::master::ParseIoThreads(io_threads_text, hardware_threads);
    const int io_threads = io_choice.threads;
    if (io_choice.automatic)
      zc::log::Info("--io-threads auto: {} network thread{} for {} hardware threads", io_threads,
                    io_threads == 1 ? "" : "s", hardware_threads);
    zc::master::MasterOptions o;
    o.listen = zc::net::ParseMasterAddress(listen, "--listen");
    o.volumes_dir = volumes;
    o.credits_per_thread = credits;
    o.refill_batch = refill;
    o.tail_credits = tail;
    o.steal = steal;
    o.io_threads = io_threads;
    o.dead_after = std::chrono::milliseconds(static_cast<int64_t>(peer_timeout * 1000));
    if (!token_file.empty()) {
      o.token = zc::net::ReadTokenFile(token_file);
    } else {
      if (!IsLoopback(o.listen.host))
        throw zc::Error("--listen " + listen +
                        ": without --token-file the master listens on loopback only");
      zc::log::Warn("no --token-file: accepting unauthenticated peers on loopback only");
    }
    zc::net::asio::io_context io;
    zc::master::Master master(io, o);
    master.Start();
    const auto ep = master.endpoint();
    std::printf("Listening on zc://%s\n", zc::net::FormatEndpoint(ep).c_str());
    std::unique_ptr<zc::master::http::HttpServer> web;
    if (!http_listen.empty()) {
      zc::master::http::HttpOptions h;
      h.listen = zc::net::ParseHostPort(http_listen, "--http");
      h.bearer_secret = o.token;
      if (o.token.empty() && !IsLoopback(h.listen.host))
        throw zc::Error("--http " + http_listen +
                        ": without --token-file the web interface listens on loopback only");
      web = std::make_unique<zc::master::http::HttpServer>(io, h, master.Access());
      master.SetObserver(web.get());
      web->Start();
      std::printf("Web interface: %s\n", web->LoginUrl().c_str());
    }
    std::fflush(stdout);
    zc::net::asio::signal_set signals(io, SIGINT, SIGTERM);
    signals.async_wait(
        zc::net::asio::bind_executor(master.executor(), [&](zc::net::error_code, int) {
          master.Stop();
          if (web) zc::net::asio::post(web->executor(), [&web] { web->Stop(); });
          io.stop();
        }));
    std::vector<std::thread> threads;
    for (int i = 1; i < io_threads; ++i) threads.emplace_back([&io] { io.run(); });
    io.run();
    for (auto& t : threads) t.join();
  } catch (const std::exception& e) {
    zc::log::Error("{}", e.what());
    return 1;
  }
  return 0;
}
