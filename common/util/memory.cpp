#include "common/util/memory.h"

#include <malloc.h>
#include <sys/mman.h>

#include <cstring>
#include <new>

namespace zc {

void KeepLargeBlocksInHeap() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // blocks below 256 MiB come from the heap
  mallopt(M_TRIM_THRESHOLD, 512 << 20);  // and freed ones stay there for the next job
}

LargeBuffer<char> AllocateLarge(size_t bytes, bool zeroed) {
  constexpr size_t kHuge = size_t{2} << 20;
  void* p = nullptr;
  size_t size = bytes;
  if (bytes >= kHuge / 4 * 3) {  // a brick cache is 1.96 MiB: one huge page
    size = (bytes + kHuge - 1) / kHuge * kHuge;
    if (posix_memalign(&p, kHuge, size) != 0) throw std::bad_alloc();
    ::madvise(p, size, MADV_HUGEPAGE);  // advice only
  } else {
    p = std::malloc(bytes == 0 ? 1 : bytes);
    if (!p) throw std::bad_alloc();
  }
  if (zeroed) std::memset(p, 0, bytes);
  return LargeBuffer<char>(static_cast<char*>(p));
}

}  // namespace zc
