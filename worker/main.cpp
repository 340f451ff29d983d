// zerocast-worker --master HOST:PORT --cache DIR [--threads N] [--token-file F] [--name NAME]
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>

#include "common/net/asio.h"
#include "common/net/auth.h"
#include "worker/worker.h"

namespace {
zc::worker::Worker* g_worker = nullptr;
}

int main(int argc, char** argv) {
  CLI::App app{"ZeroCast worker: renders tiles of the volumes a master serves"};
  std::string master, cache, token_file, name;
  int threads = 0;
  app.add_option("--master", master, "HOST:PORT of the master")->required();
  app.add_option("--cache", cache, "directory for cached volumes")->required();
  app.add_option("--threads", threads, "render threads (default: hardware threads)");
  app.add_option("--token-file", token_file, "shared secret of the master");
  app.add_option("--name", name, "name shown by `zerocast workers` (default: host-pid)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    zc::worker::WorkerOptions o;
    o.master = zc::net::ParseHostPort(master, "--master");
    o.cache_dir = cache;
    o.threads = threads;
    o.name = name;
    if (!token_file.empty()) o.token = zc::net::ReadTokenFile(token_file);
    zc::worker::Worker worker(o);
    g_worker = &worker;
    std::signal(SIGINT, [](int) { g_worker->Stop(); });
    std::signal(SIGTERM, [](int) { g_worker->Stop(); });
    return worker.Run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "zerocast-worker: error: %s\n", e.what());
    return 1;
  }
}
