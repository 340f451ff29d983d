// The packet kernel: L rays traced together in SIMD lanes, written once with Google Highway and
// compiled for every instruction set Highway targets here (x86: EMU128, SSSE3, SSE4, AVX2,
// AVX-512; Arm: NEON), the best one the CPU has chosen at run time. L is the number of floats
// a vector holds (4, 8 or 16), the packet 2×2, 4×2 or 4×4 pixels.
//
// Every lane performs exactly the one-ray march's operations on its own ray (ray_march.h), in
// the same order — only several rays share an instruction, no FMA contraction, no
// reassociation — so each pixel has the one-ray march's bits on every target and every worker
// of a mixed farm. The lanes step through the sample index k together; a lane takes sample k
// when k is in its range and not inside a region it skips; a lane entering another cell asks
// the visibility alone.
#pragma once

#include <cstdint>
#include <vector>

namespace zc::render {

struct MarchContext;
struct PacketRect;

struct PacketKernel {
  int lanes = 1;                         // rays per packet
  int pixels_wide = 1, pixels_high = 1;  // the packet's pixels
  void (*render)(MarchContext&, const PacketRect&) = nullptr;
  const char* target = "";  // Highway's name of the instruction set
};

// The kernel of the best instruction set this CPU has (or the one tests allow) for frames of
// `values_per_voxel` (1, or 4 for RGB) and shading on or off.
PacketKernel ChoosePacketKernel(int values_per_voxel, bool shade);

// Every instruction set the kernel is compiled for that this CPU runs (Highway target bits).
std::vector<int64_t> PacketKernelTargets();
const char* PacketKernelTargetName(int64_t target);

// Tests only: while one lives, kernels chosen afterwards use instruction set `target` (one of
// PacketKernelTargets()); the CPU's best again once it goes.
class ScopedPacketTargetForTesting {
 public:
  explicit ScopedPacketTargetForTesting(int64_t target);
  ~ScopedPacketTargetForTesting();
  ScopedPacketTargetForTesting(const ScopedPacketTargetForTesting&) = delete;
  ScopedPacketTargetForTesting& operator=(const ScopedPacketTargetForTesting&) = delete;
};

}  // namespace zc::render
