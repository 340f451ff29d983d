#include "master/io_threads.h"

#include <algorithm>

#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::master {

int AutoIoThreads(unsigned hardware_threads) {
  return std::clamp(static_cast<int>(hardware_threads / 2), 1, 4);
}

IoThreadsChoice ParseIoThreads(const std::string& text, unsigned hardware_threads) {
  if (text == "auto") return {AutoIoThreads(hardware_threads), true};
  const long long n = ParseInt(text, "--io-threads");
  if (n < 1 || n > 64)
    throw Error("--io-threads " + text + ": expected auto or a number of threads from 1 to 64");
  return {static_cast<int>(n), false};
}

}  // namespace zc::master
