#include "common/render/ray_march.h"

#include <algorithm>
#include <cmath>

namespace zc::render {

int64_t RegionEnd(const MarchContext& m, const RayCoords& rc, int64_t k, int64_t last,
                  const int64_t* lo, const int64_t* hi) {
  // Sample kk's base voxels, as kernels::Split3 computes them (its clamp, without the
  // fractions: for every q but NaN the same integers).
  auto inside = [&](int64_t kk) {
    const double kd = static_cast<double>(kk);
    for (int a = 0; a < 3; ++a) {
      const double q = std::min(m.top[a], std::max(0.0, rc.q0[a] + kd * rc.dq[a]));
      const int64_t b = static_cast<int64_t>(q);
      if (b < lo[a] || b >= hi[a]) return false;
    }
    return true;
  };
  // Bisection between an inside `good` and an outside `bad`.
  auto bisect = [&](int64_t good, int64_t bad) {
    while (bad - good > 1) {
      const int64_t mid = good + (bad - good) / 2;
      if (inside(mid))
        good = mid;
      else
        bad = mid;
    }
    return good;
  };
  // Where the ray's q0 + k·dq meets the region's faces gives the answer to within a sample or
  // two: the predicate checks it and the step next to it (a gallop and bisection take over
  // should it be further off). The first crossing of a face the base voxel can cross
  // (clamping keeps it in [0, top]).
  double cross = static_cast<double>(last);
  for (int a = 0; a < 3; ++a) {
    const double d = rc.dq[a];
    if (d > 0 && static_cast<double>(hi[a]) <= m.top[a])
      cross = std::min(cross, (static_cast<double>(hi[a]) - rc.q0[a]) * rc.inv_dq[a]);
    else if (d < 0 && lo[a] > 0)
      cross = std::min(cross, (static_cast<double>(lo[a]) - rc.q0[a]) * rc.inv_dq[a]);
  }
  cross = std::floor(cross);  // ≤ last
  const int64_t g = cross >= static_cast<double>(k) ? static_cast<int64_t>(cross) : k;
  if (inside(g)) {
    if (g == last || !inside(g + 1)) return g;
    int64_t step = 2;  // further off than estimated: gallop on from g + 1
    int64_t good = g + 1;
    while (good + step <= last && inside(good + step)) {
      good += step;
      step *= 2;
    }
    return good + step > last ? bisect(good, last + 1) : bisect(good, good + step);
  }
  if (inside(g - 1)) return g - 1;  // g > k here: k is inside
  return bisect(k, g - 1);
}

int64_t SkipEnd(const MarchContext& m, const RayCoords& rc, int64_t k, int64_t last,
                const int64_t* base, int shift) {
  int64_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = (base[a] >> shift) << shift;
    hi[a] = lo[a] + (int64_t{1} << shift);
  }
  return RegionEnd(m, rc, k, last, lo, hi);
}

namespace {

// docs/design.md §3 for one ray: samples k in the box, front to back. m.cur_* is the cell of the
// last sample taken and its brick; a sample in another cell first asks the visibility and skips the
// invisible region it entered (exactly: RegionEnd uses the sampler's coordinates).
template <int kVpv>
void March(MarchContext& m, int x, int y, float* out) {
  const Ray ray = m.camera.PixelRay(x, y);
  const RayCoords rc = m.frame.CoordsOf(ray);
  const SampleRange range = SampleIndexRange(rc.AsVoxelRay(), m.box_min, m.box_max, 1.0);
  const float dir[3] = {static_cast<float>(ray.dir.x), static_cast<float>(ray.dir.y),
                        static_cast<float>(ray.dir.z)};
  uint64_t samples = 0, skipped = 0;
  float acc[4] = {0, 0, 0, 0};  // C (r, g, b) and A
  for (int64_t k = range.first; k <= range.last; ++k) {
    int64_t base[3];
    float f[3];
    kernels::Split3(rc.q0, rc.dq, m.top, k, base, f);
    const int64_t cx = base[0] >> 2, cy = base[1] >> 2, cz = base[2] >> 2;
    if (cx != m.cur_cell[0] || cy != m.cur_cell[1] || cz != m.cur_cell[2]) {
      if (const int shift = m.InvisibleShift(cx, cy, cz)) {
        const int64_t end = SkipEnd(m, rc, k, range.last, base, shift);
        skipped += static_cast<uint64_t>(end - k + 1);
        k = end;
        continue;
      }
      m.cur_cell[0] = cx;
      m.cur_cell[1] = cy;
      m.cur_cell[2] = cz;
      m.cur_slot = m.bricks.Get(cx, cy, cz);
    }
    ++samples;
    m.bricks.EnsureParts(m.cur_slot, cx, cy, cz, PartsRead(base[0], base[1], base[2]));
    const size_t voxel =
        m.cur_slot * kBrickVoxels +
        static_cast<size_t>((base[0] & 3) +
                            kBrickEdge * ((base[1] & 3) + kBrickEdge * (base[2] & 3)));
    const float* p = m.bricks.values() + voxel * kVpv;
    float rgba[4];
    kernels::TableRgba(m.table, kernels::Trilinear<kVpv>(p + kVpv - 1, f), rgba);
    if (!(rgba[3] > 0.0f)) continue;  // w = 0: no sum would change
    if (!m.visible.empty()) m.MarkVisible(cx, cy, cz);
    if constexpr (kVpv == 4)
      for (int ch = 0; ch < 3; ++ch) rgba[ch] = kernels::Trilinear<4>(p + ch, f) * (1.0f / 255.0f);
    if (m.shade) {
      if (!m.bricks.HasGradients(m.cur_slot)) m.bricks.BuildGradients(m.cur_slot, cx, cy, cz);
      const float* gp = m.bricks.gradients() + voxel * kGradientStride;
      float g[3], world[3];
      for (int c = 0; c < 3; ++c) g[c] = kernels::Trilinear<kGradientStride>(gp + c, f);
      kernels::GradientToWorld(m.gradient_matrix.data(), g, world);
      kernels::Shade(world, dir, m.shading, rgba);
    }
    // Front to back, premultiplied: w = (1 − A)·α′, C += w·rgb, A += w.
    const float w = (1.0f - acc[3]) * rgba[3];
    for (int c = 0; c < 3; ++c) acc[c] += w * rgba[c];
    acc[3] += w;
    if (acc[3] >= m.ert) {
      ++m.counters.rays_terminated;
      break;
    }
  }
  m.counters.samples += samples;
  m.counters.samples_skipped += skipped;
  m.Finish(acc[0], acc[1], acc[2], acc[3], out);
}

}  // namespace

void MarchRay(MarchContext& m, int x, int y, float* out) {
  if (m.vpv == 1)
    March<1>(m, x, y, out);
  else
    March<4>(m, x, y, out);
}

}  // namespace zc::render
