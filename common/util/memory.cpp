#include "common/util/memory.h"

#include <malloc.h>

namespace zc {

void KeepLargeBlocksInHeap() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // blocks below 256 MiB come from the heap
  mallopt(M_TRIM_THRESHOLD, 512 << 20);  // and freed ones stay there for the next job
}

}  // namespace zc
