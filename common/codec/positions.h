// Which detail positions of a cell survive, as the smallest fixed-size field per count: a set of
// n positions out of m is its rank among all C(m, n) such sets (the combinatorial number
// system, colex order: rank = Σᵢ C(pᵢ, i) for p₁ < p₂ < … < pₙ), in ⌈log₂ C(m, n)⌉ bits. The
// field's size depends only on n, so a record's size still follows from its cell header and
// random access stays O(1); 3 of 7 level-2 positions take 6 bits (a mask took 7), 4 of 56
// level-1 positions 19 bits (a list took 24). Ranks of up to 53 bits (C(56, 28)) fit a word.
#pragma once

#include <array>
#include <bit>
#include <cstdint>

namespace zc::codec {

// C(p, i) for p < 57, i < 57.
struct BinomialTable {
  std::array<std::array<uint64_t, 57>, 57> c{};
  constexpr BinomialTable() {
    for (int p = 0; p < 57; ++p) {
      c[p][0] = 1;
      for (int i = 1; i <= p; ++i) c[p][i] = c[p - 1][i - 1] + (i < p ? c[p - 1][i] : 0);
    }
  }
  constexpr uint64_t operator()(int p, int i) const { return i > p ? 0 : c[p][i]; }
};
inline constexpr BinomialTable kBinomial{};

// Bits of the rank field of n positions out of m (m ≤ 56).
constexpr int RankBits(int m, int n) {
  const uint64_t count = kBinomial(m, n);
  return count <= 1 ? 0 : 64 - std::countl_zero(count - 1);
}

// Rank of the set `mask` (bits below m) among the sets of its size.
inline uint64_t RankOf(uint64_t mask) {
  uint64_t rank = 0;
  int i = 0;
  for (uint64_t m = mask; m; m &= m - 1) rank += kBinomial(std::countr_zero(m), ++i);
  return rank;
}

// C(p, i) by i, then p (p < 64; 0 where i > p, and for p ≥ 57): each i's row is increasing
// in p, for a binary search.
struct BinomialRows {
  std::array<std::array<uint64_t, 64>, 57> row{};
  constexpr BinomialRows() {
    for (int i = 0; i < 57; ++i)
      for (int p = 0; p < 57; ++p) row[i][p] = kBinomial(p, i);
  }
};
inline constexpr BinomialRows kBinomialRows{};

// The set of n positions out of m with this rank. A rank out of range (a damaged file) still
// yields n distinct positions below m.
inline uint64_t SetOfRank(uint64_t rank, int m, int n) {
  uint64_t mask = 0;
  int limit = m;  // positions below this are free
  for (int i = n; i > 0; --i) {
    // The largest p < limit with C(p, i) ≤ rank: C(i − 1, i) = 0, so p ≥ i − 1.
    const uint64_t* row = kBinomialRows.row[i].data();
    int lo = i - 1, span = limit - lo;  // p in [lo, lo + span)
    while (span > 1) {
      const int half = span / 2;
      if (row[lo + half] <= rank) lo += half;
      span -= half;
    }
    rank -= row[lo];
    mask |= uint64_t{1} << lo;
    limit = lo;
  }
  return mask;
}

}  // namespace zc::codec
