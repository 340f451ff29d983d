// zerocast-worker --master [zc://]HOST[:PORT] --cache DIR [--threads N] [--token-file F] [--name
// NAME]
//                 [--peers HOST:PORT]
#include <CLI/CLI.hpp>
#include <cctype>
#include <cstdio>
#include <cstdlib>

#include "common/net/address.h"
#include "common/net/asio.h"
#include "common/net/auth.h"
#include "common/util/check.h"
#include "common/util/log.h"
#include "common/util/memory.h"
#include "common/util/strings.h"
#include "worker/worker.h"

namespace {

// "10G", "512M", "4096": bytes, with an optional K, M, G or T suffix (powers of 1024).
uint64_t ParseByteSize(const std::string& text, const char* flag) {
  std::string digits = text;
  uint64_t unit = 1;
  const char suffix = digits.empty() ? '\0' : static_cast<char>(std::toupper(digits.back()));
  if (suffix == 'K' || suffix == 'M' || suffix == 'G' || suffix == 'T') {
    unit = suffix == 'K'   ? 1ull << 10
           : suffix == 'M' ? 1ull << 20
           : suffix == 'G' ? 1ull << 30
                           : 1ull << 40;
    digits.pop_back();
  }
  const long long n = zc::ParseInt(digits, flag);
  if (n <= 0) throw zc::Error(std::string(flag) + " must be positive, got '" + text + "'");
  return static_cast<uint64_t>(n) * unit;
}

}  // namespace

int main(int argc, char** argv) {
  zc::KeepLargeBlocksInHeap();
  CLI::App app{"ZeroCast worker: renders tiles of the volumes a master serves"};
  app.set_version_flag("--version", std::string("zerocast-worker ") + ZC_VERSION);
  std::string master, cache, token_file, name;
  int threads = 0;
  std::string cache_limit = "10G", peers;
  app.add_option("--master", master, "[zc://]HOST[:PORT] of the master")
      ->envname("ZEROCAST_MASTER")
      ->required();
  app.add_option("--cache", cache, "directory for cached volumes")->required();
  app.add_option("--threads", threads, "render threads (default: hardware threads)");
  app.add_option("--token-file", token_file, "shared secret of the master")
      ->envname("ZEROCAST_TOKEN_FILE");
  app.add_option("--name", name, "name shown by `zerocast workers` (default: host-pid)");
  app.add_option("--cache-limit", cache_limit,
                 "bytes of cached volumes kept (suffix K, M, G); LRU eviction")
      ->capture_default_str();
  app.add_option("--peers", peers,
                 "HOST:PORT where this worker serves its part of a volume to the other workers "
                 "in redistribute jobs (port 0: any free port; without --token-file a loopback "
                 "address only)");
  std::string log_level = "info";
  app.add_option("--log-level", log_level,
                 std::string("what the log on stderr shows: ") + zc::log::kLevelNames)
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    zc::log::Init("zerocast-worker", log_level);
    zc::worker::WorkerOptions o;
    const char* env_master = std::getenv("ZEROCAST_MASTER");
    o.master = zc::net::ParseMasterAddress(
        master, env_master && master == env_master ? "ZEROCAST_MASTER" : "--master");
    o.cache_dir = cache;
    o.threads = threads;
    o.name = name;
    if (!peers.empty()) o.peers = zc::net::ParseHostPort(peers, "--peers");
    if (!token_file.empty()) o.token = zc::net::ReadTokenFile(token_file);
    o.cache_limit = ParseByteSize(cache_limit, "--cache-limit");
    zc::worker::Worker worker(o);  // stops on SIGINT / SIGTERM
    return worker.Run();
  } catch (const std::exception& e) {
    zc::log::Error("{}", e.what());
    return 1;
  }
}
