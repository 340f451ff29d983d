// Process-wide allocator settings for the daemons (zerocast-master, zerocast-worker).
#pragma once

namespace zc {

// Frames, bands and tile results of megabytes come and go with every job. glibc maps blocks
// above its threshold afresh each time and unmaps them on free, so every job pays a page fault
// per 4 KiB (measured: 64 of a master's 72 ms of CPU per 512×1024 frame on this VM). Keeps such
// blocks in the heap for reuse instead. Call once at the start of main.
void KeepLargeBlocksInHeap();

}  // namespace zc
