// Timing for benchmarks: runs compared in one process, interleaved, medians of repeats, so a
// shared, noisy machine disturbs both sides alike.
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>
#include <vector>

namespace zc::bench {

inline double Seconds(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

inline double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

// Median seconds of `repeats` runs of f.
inline double MedianSeconds(int repeats, const std::function<void()>& f) {
  std::vector<double> v;
  for (int r = 0; r < repeats; ++r) v.push_back(Seconds(f));
  return Median(v);
}

// Runs a and b alternately `repeats` times; returns their median seconds.
inline std::pair<double, double> CompareInterleaved(const std::function<void()>& a,
                                                    const std::function<void()>& b, int repeats) {
  std::vector<double> ta, tb;
  for (int r = 0; r < repeats; ++r) {
    if (r % 2 == 0) {
      ta.push_back(Seconds(a));
      tb.push_back(Seconds(b));
    } else {
      tb.push_back(Seconds(b));
      ta.push_back(Seconds(a));
    }
  }
  return {Median(ta), Median(tb)};
}

// Keeps a value alive so the optimizer cannot drop the work that made it.
template <typename T>
inline void DoNotOptimize(const T& v) {
  asm volatile("" : : "r,m"(v) : "memory");
}

}  // namespace zc::bench
