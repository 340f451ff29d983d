// GCC's __builtin_shuffle for clang, which has no equivalent taking a run-time mask: the codec's
// vector kernels (GCC vector extensions) compile in the clang build of the fuzz targets
// (cmake/ZcFuzz.cmake force-includes this file there only). Element by element, with GCC's
// rule that each mask index is taken modulo the number of input elements, so the results are
// the same; the speed of this build does not matter.
#pragma once

#if defined(__clang__) && defined(__cplusplus)
template <typename V, typename M>
inline V ZcCompatShuffle(V a, M mask) {
  constexpr int n = static_cast<int>(sizeof(V) / sizeof(a[0]));
  V r = a;
  for (int i = 0; i < n; ++i) r[i] = a[static_cast<int>(mask[i]) & (n - 1)];
  return r;
}
template <typename V, typename M>
inline V ZcCompatShuffle(V a, V b, M mask) {
  constexpr int n = static_cast<int>(sizeof(V) / sizeof(a[0]));
  V r = a;
  for (int i = 0; i < n; ++i) {
    const int k = static_cast<int>(mask[i]) & (2 * n - 1);
    r[i] = k < n ? a[k] : b[k - n];
  }
  return r;
}
#define __builtin_shuffle(...) ZcCompatShuffle(__VA_ARGS__)
#endif
