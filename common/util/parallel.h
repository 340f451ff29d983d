// The one way algorithms run in parallel: a dynamic parallel-for over an index range.
#pragma once

#include <cstdint>
#include <functional>

namespace zc {

// Number of hardware threads (at least 1).
int HardwareThreads();

// Calls body(i) for every i in [0, count) on up to `threads` threads (0 = hardware threads).
// Indices are handed out dynamically in chunks of `grain`. The first exception thrown by a body
// is rethrown on the caller's thread after all threads stop.
void ParallelFor(int64_t count, int threads, const std::function<void(int64_t)>& body,
                 int64_t grain = 1);

// Same, but the body also gets the index of the thread (0 .. threads-1) running it, so callers
// can keep per-thread state such as caches and counters.
void ParallelForWithThread(int64_t count, int threads,
                           const std::function<void(int64_t index, int thread)>& body,
                           int64_t grain = 1);

}  // namespace zc
