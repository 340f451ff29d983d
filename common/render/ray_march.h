// Internal to common/render: the one-ray march, docs/design.md §3 written out for a single ray. It
// is the definition the packet kernel reproduces lane by lane (tests compare their bits), the path
// of rays a packet cannot hold, and the search for where a skipped region ends, which both use.
#pragma once

#include <cstdint>

#include "common/render/march_context.h"

namespace zc::render {

// Traces the ray of pixel (x, y) and writes its pixel (channels of the scene) at out.
void MarchRay(MarchContext& m, int x, int y, float* out);

// Largest k' ≥ k (≤ last) whose base voxel stays in [lo, hi) on every axis, given that k's
// does. Base voxels move monotonically along a ray, so the samples inside are k..k' and a
// search on the very coordinates the sampler computes is exact.
int64_t RegionEnd(const MarchContext& m, const RayCoords& rc, int64_t k, int64_t last,
                  const int64_t* lo, const int64_t* hi);

// The last sample index ≥ k of the invisible region of edge 2^shift holding sample k's base.
int64_t SkipEnd(const MarchContext& m, const RayCoords& rc, int64_t k, int64_t last,
                const int64_t* base, int shift);

}  // namespace zc::render
