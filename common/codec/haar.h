// The integer 3-D Haar (Walsh–Hadamard) transform on 2×2×2 groups, the heart of zero-bit
// encoding. Index bits are (x, y, z) = (bit 0, bit 1, bit 2) of the 0..7 index, for voxels of a
// group and for the bands k of its coefficients alike:
//   S_k = Σ_e (−1)^popcount(k & e) v_e            (forward: sums, exact in int32)
//   v_e = (Σ_k (−1)^popcount(k & e) S_k) / 8      (inverse: H·H = 8·I, exact for exact S)
#pragma once

#include <cstdint>

namespace zc::codec {

// In-place unnormalized 8-point Hadamard butterfly (12 adds/subs).
template <typename T>
inline void Hadamard8(T* v) {
  for (int bit = 1; bit < 8; bit <<= 1) {
    for (int i = 0; i < 8; ++i) {
      if (i & bit) continue;
      const T a = v[i], b = v[i | bit];
      v[i] = a + b;
      v[i | bit] = a - b;
    }
  }
}

// Division by 8 rounding half up; exact when x is a multiple of 8 (the lossless case).
inline int32_t RoundDiv8(int32_t x) {
  return (x + 4) >> 3;
}

// Cell-local voxel index (x fastest, 4×4×4) of element e of group g.
constexpr int CellVoxelIndex(int g, int e) {
  const int x = 2 * (g & 1) + (e & 1);
  const int y = 2 * ((g >> 1) & 1) + ((e >> 1) & 1);
  const int z = 2 * ((g >> 2) & 1) + ((e >> 2) & 1);
  return x + 4 * y + 16 * z;
}

}  // namespace zc::codec
