// Process-wide allocator settings for the daemons, and memory for large caches.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <vector>

namespace zc {

// Frames, bands and tile results of megabytes come and go with every job. glibc maps blocks
// above its threshold afresh each time and unmaps them on free, so every job pays a page fault
// per 4 KiB (measured: 64 of a master's 72 ms of CPU per 512×1024 frame on this VM). Keeps such
// blocks in the heap for reuse instead. Call once at the start of main.
void KeepLargeBlocksInHeap();

struct FreeDeleter {
  void operator()(void* p) const { std::free(p); }
};
template <typename T>
using LargeBuffer = std::unique_ptr<T, FreeDeleter>;

// `bytes` of memory for a cache read at random or a buffer of megabytes: from 1.5 MiB on, whole
// 2 MiB pages where the kernel offers them (transparent huge pages on request; 4 KiB pages if
// refused). This VM's 4 KiB page faults cost ~11 µs each (a zeroed 4 MiB std::vector: 14–17 ms;
// in huge pages 0.5–1.7 ms), and a cache's entries lie anywhere, so in 4 KiB pages each costs a
// TLB miss too. `zeroed`: every byte 0. Throws std::bad_alloc.
LargeBuffer<char> AllocateLarge(size_t bytes, bool zeroed);

// An allocator in AllocateLarge's pages, for buffers of megabytes written in full (a frame's
// pixels).
template <typename T>
struct LargeAllocator {
  using value_type = T;
  LargeAllocator() = default;
  template <typename U>
  LargeAllocator(const LargeAllocator<U>&) {}  // NOLINT(google-explicit-constructor)
  T* allocate(size_t n) {
    return reinterpret_cast<T*>(AllocateLarge(n * sizeof(T), false).release());
  }
  void deallocate(T* p, size_t) { std::free(p); }
  friend bool operator==(const LargeAllocator&, const LargeAllocator&) { return true; }
};
using FloatBuffer = std::vector<float, LargeAllocator<float>>;

}  // namespace zc
