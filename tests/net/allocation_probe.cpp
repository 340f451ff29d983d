#include "tests/net/allocation_probe.h"

#include <atomic>
#include <cstdlib>
#include <new>

#include "common/util/check.h"

namespace {

std::atomic<bool> recording{false};
std::atomic<size_t> largest_allocation{0};

}  // namespace

void* operator new(size_t size) {
  if (recording.load(std::memory_order_relaxed)) {
    size_t seen = largest_allocation.load(std::memory_order_relaxed);
    while (size > seen && !largest_allocation.compare_exchange_weak(seen, size)) {
    }
  }
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}

void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, size_t) noexcept {
  std::free(p);
}

namespace zc::net::testing {

AllocationProbe::AllocationProbe() {
  ZC_CHECK(!recording.load());  // one probe at a time
  largest_allocation.store(0);
  recording.store(true);
}
AllocationProbe::~AllocationProbe() {
  recording.store(false);
}
size_t AllocationProbe::largest() const {
  return largest_allocation.load();
}

}  // namespace zc::net::testing
