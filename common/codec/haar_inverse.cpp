// The inverse Haar transform of one cell from its dense coefficients (haar_inverse.h).
#include "common/codec/haar_inverse.h"

#include <cstring>
#include <type_traits>

#include "common/codec/avx2_clones.h"

namespace zc::codec {
namespace {

// Inverse transform of a cell from dense coefficients: t[0..7] the level-2 sums (t[0] = cell
// sum), d[8k + g] (k = 1..7) the level-1 detail sums S_k of group g. Level 2 gives every group's
// S0 = round(Σ_k sign(k, g) t[k] / 8); level 1 is then an 8-point butterfly across vectors whose
// lanes are the 8 groups (c[k] lane g = S_k of g), giving c[e] lane g = voxel e of group g
// times 8. Integer arithmetic that wraps alike everywhere, so every instruction set gives the
// same voxels, and the sums are those of any order of adding the same terms.
typedef int32_t Lanes8 __attribute__((vector_size(32)));
typedef float Floats8 __attribute__((vector_size(32)));

// The level-1 butterfly in place: c[k] lane g = S_k of group g → c[e] lane g = the synthesis
// sum of voxel e of group g.
__attribute__((always_inline)) inline void Level1Butterfly(Lanes8* c) {
  for (int bit = 1; bit < 8; bit <<= 1)
    for (int k = 0; k < 8; ++k) {
      if (k & bit) continue;
      const Lanes8 a = c[k], b = c[k | bit];
      c[k] = a + b;
      c[k | bit] = a - b;
    }
}

// c[e] lane g (voxel e of group g) → out in voxel order, x fastest. Element e = ex + 2ey + 4ez
// of group g = gx + 2gy + 4gz is voxel x = 2gx + ex, y = 2gy + ey, z = 2gz + ez. Interleaving
// c[e] and c[e + 1] (ex = 0, 1) gives rows of 4 voxels (x = 0..3): the low interleave gy = 0,
// the high one gy = 1, each 128-bit half one gz. Output rows of 8 (y = 2gy, 2gy + 1 at one z)
// pair the halves of ey = 0 and ey = 1.
template <typename Out>
__attribute__((always_inline)) inline void StoreVoxelOrder(const Lanes8* c, Out* out) {
  const Lanes8 lo_mix = {0, 8, 1, 9, 4, 12, 5, 13}, hi_mix = {2, 10, 3, 11, 6, 14, 7, 15};
  const Lanes8 low_halves = {0, 1, 2, 3, 8, 9, 10, 11}, high_halves = {4, 5, 6, 7, 12, 13, 14, 15};
  Lanes8 rows[2][2][2];  // [gy][ez][ey]
  for (int ez = 0; ez < 2; ++ez)
    for (int ey = 0; ey < 2; ++ey) {
      const Lanes8 a = c[2 * ey + 4 * ez], b = c[1 + 2 * ey + 4 * ez];
      rows[0][ez][ey] = __builtin_shuffle(a, b, lo_mix);
      rows[1][ez][ey] = __builtin_shuffle(a, b, hi_mix);
    }
  for (int j = 0; j < 8; ++j) {
    const int gy = j & 1, z = j >> 1, ez = z & 1, gz = z >> 1;
    const Lanes8 v =
        __builtin_shuffle(rows[gy][ez][0], rows[gy][ez][1], gz ? high_halves : low_halves);
    if constexpr (std::is_same_v<Out, float>) {
      const Floats8 f = __builtin_convertvector(v, Floats8);
      std::memcpy(out + 8 * j, &f, sizeof f);
    } else {
      std::memcpy(out + 8 * j, &v, sizeof v);
    }
  }
}

template <typename Out>
__attribute__((always_inline)) inline void InverseCellBody(const int32_t* t, const int32_t* d,
                                                           int32_t lo, int32_t hi, Out* out) {
  // Level 2 within one vector (lanes k → lanes g): per index bit, a lane adds its partner
  // (lane ^ bit) or, with the bit set, subtracts itself from it.
  Lanes8 c[8];
  std::memcpy(&c[0], t, sizeof(Lanes8));
  const Lanes8 lane = {0, 1, 2, 3, 4, 5, 6, 7};
  for (int bit = 1; bit < 8; bit <<= 1) {
    const Lanes8 partner = __builtin_shuffle(c[0], lane ^ bit);
    c[0] = (lane & bit) ? partner - c[0] : c[0] + partner;
  }
  c[0] = (c[0] + 4) >> 3;
  for (int k = 1; k < 8; ++k) std::memcpy(&c[k], d + 8 * k, sizeof(Lanes8));
  Level1Butterfly(c);
  const Lanes8 vlo = lo + Lanes8{}, vhi = hi + Lanes8{};
  for (int e = 0; e < 8; ++e) {
    Lanes8 q = (c[e] + 4) >> 3;
    q = q < vlo ? vlo : q;
    c[e] = q > vhi ? vhi : q;
  }
  StoreVoxelOrder(c, out);
}

}  // namespace

ZC_AVX2_CLONES void InverseCell(const int32_t* t, const int32_t* d, int32_t lo, int32_t hi,
                                int32_t* out) {
  InverseCellBody(t, d, lo, hi, out);
}
ZC_AVX2_CLONES void InverseCellToFloat(const int32_t* t, const int32_t* d, int32_t lo, int32_t hi,
                                       float* out) {
  InverseCellBody(t, d, lo, hi, out);
}
// The level-1 synthesis sums of a cell's dense level-1 coefficients (d[8k + g] = S_k of group
// g, k = 1..7), per voxel x fastest: Σₖ (−1)^popcount(k & e) S_k for voxel e of group g.
ZC_AVX2_CLONES void Level1Sums(const int32_t* d, int32_t* out) {
  Lanes8 c[8];
  c[0] = Lanes8{};
  for (int k = 1; k < 8; ++k) std::memcpy(&c[k], d + 8 * k, sizeof(Lanes8));
  Level1Butterfly(c);
  StoreVoxelOrder(c, out);
}

}  // namespace zc::codec
