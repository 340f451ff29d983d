#include "common/util/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace zc {

int HardwareThreads() {
  return std::max(1u, std::thread::hardware_concurrency());
}

void ParallelForWithThread(int64_t count, int threads,
                           const std::function<void(int64_t, int)>& body, int64_t grain) {
  if (count <= 0) return;
  if (threads <= 0) threads = HardwareThreads();
  grain = std::max<int64_t>(1, grain);
  const int64_t chunks = (count + grain - 1) / grain;
  threads = static_cast<int>(std::min<int64_t>(threads, chunks));
  std::atomic<int64_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto run = [&](int thread) {
    while (!failed.load(std::memory_order_relaxed)) {
      const int64_t begin = next.fetch_add(grain, std::memory_order_relaxed);
      if (begin >= count) break;
      const int64_t end = std::min(count, begin + grain);
      try {
        for (int64_t i = begin; i < end; ++i) body(i, thread);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  if (threads == 1) {
    run(0);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(threads - 1);
    for (int t = 1; t < threads; ++t) pool.emplace_back(run, t);
    run(0);
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

void ParallelFor(int64_t count, int threads, const std::function<void(int64_t)>& body,
                 int64_t grain) {
  ParallelForWithThread(
      count, threads, [&](int64_t i, int) { body(i); }, grain);
}

}  // namespace zc
