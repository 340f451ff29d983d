// How many threads run the master's network (reading, parsing and writing connections; the
// scheduling stays on one strand): `--io-threads N` or `auto`, chosen from the host.
#pragma once

#include <string>

namespace zc::master {

// For `auto`: half the host's hardware threads, at least 1 (a 2-thread host keeps one, so the
// scheduling strand and the network do not fight for its cores) and at most 4 (the largest
// network the farm's simulation was shown to gain from, docs/experiments.md).
int AutoIoThreads(unsigned hardware_threads);

struct IoThreadsChoice {
  int threads = 1;
  bool automatic = false;
};
// "auto" or an integer 1..64; throws zc::Error naming --io-threads otherwise.
IoThreadsChoice ParseIoThreads(const std::string& text, unsigned hardware_threads);

}  // namespace zc::master
