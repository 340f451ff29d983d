// ZC_AVX2_CLONES: compile a function for AVX2 and for the baseline, chosen at run time, for the
// codec's integer and float vector kernels (every clone performs the same operations, so every
// CPU gives the same bits).
#pragma once

// The thread sanitizer instruments the clones' resolver, which the loader runs before the
// sanitizer's runtime exists: no clones in that build (ZC_TSAN).
#if defined(__SANITIZE_THREAD__)
#define ZC_AVX2_CLONES
#else
#define ZC_AVX2_CLONES __attribute__((target_clones("avx2", "default")))
#endif
