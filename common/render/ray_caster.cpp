#include "common/render/ray_caster.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "common/codec/format.h"
#include "common/render/sample_kernels.h"
#include "common/util/check.h"

namespace zc::render {
namespace {

using kernels::kBrickEdge;

#if defined(__SSE4_1__)
#define ZC_RENDER_PACKETS 1
#include <smmintrin.h>
#else
#define ZC_RENDER_PACKETS 0
#endif
constexpr int kBrickVoxels = kBrickEdge * kBrickEdge * kBrickEdge;
// What a packet's idle lanes read: finite values, never composited (their weight is 0).
alignas(16) constexpr float kZeroBrick[kBrickVoxels] = {};

// x^p for the specular term: exact repeated multiplication for integer p (the default 20), so
// every machine computes the same bits; std::pow otherwise.
float PowShininess(float x, double p) {
  if (p == std::floor(p) && p >= 0 && p <= 1024) {
    float result = 1.0f, base = x;
    for (auto e = static_cast<unsigned>(p); e; e >>= 1) {
      if (e & 1) result *= base;
      base *= base;
    }
    return result;
  }
  return std::pow(x, static_cast<float>(p));
}

}  // namespace

void ValidateRequest(const RenderRequest& r) {
  if (r.width <= 0 || r.height <= 0 || r.width > 65536 || r.height > 65536)
    throw Error("--size: width and height must be within 1..65536, got " + std::to_string(r.width) +
                "x" + std::to_string(r.height));
  if (!std::isfinite(r.step) || r.step < 1e-4)
    throw Error("--step must be a finite number >= 0.0001 (in voxel spacings), got " +
                std::to_string(r.step));
  if (!std::isfinite(r.ert) || r.ert <= 0 || r.ert > 1)
    throw Error("--ert must lie in (0, 1], got " + std::to_string(r.ert));
  for (float c : r.background)
    if (!(c >= 0.0f && c <= 1.0f)) throw Error("--background: every component must lie in [0, 1]");
  ValidateCameraParams(r.camera);
}

std::vector<uint8_t> Visibility::VisibleEntries(const BakedTransferFunction& table) {
  std::vector<uint8_t> v(table.table().size());
  for (size_t i = 0; i < v.size(); ++i) v[i] = table.table()[i].a > 0.0f;
  return v;
}

Visibility::Visibility(const VolumeSource& source, const BakedTransferFunction& table,
                       bool skipping)
    : source_(&source),
      skipping_(skipping),
      vmin_(table.vmin()),
      vmax_(table.vmax()),
      visible_entries_(VisibleEntries(table)) {
  const auto bc = source.block_counts();
  const int64_t nb = bc[0] * bc[1] * bc[2];
  block_visible_.assign(static_cast<size_t>((nb + 63) / 64), 0);
  supercell_visible_.assign(static_cast<size_t>(nb), 0);
  cell_visible_.assign(static_cast<size_t>(nb), 0);
  // Float interpolation and the float conversion to data units can step an ulp outside a
  // range computed in double: widen every range before asking the table.
  auto visible = [&](ValueRange r) {
    if (!skipping) return true;
    const double eps = (std::abs(r.min) + std::abs(r.max) + 1.0) * 1e-6;
    return table.AnyVisible(r.min - eps, r.max + eps);
  };
  for (int64_t b = 0; b < nb; ++b) {
    if (!visible(source.BlockRange(b))) continue;
    block_visible_[b >> 6] |= 1ull << (b & 63);
    for (int s = 0; s < 8; ++s) {
      if (!visible(source.SupercellRange(b, s))) continue;
      supercell_visible_[b] |= static_cast<uint8_t>(1u << s);
      for (int c = 8 * s; c < 8 * s + 8; ++c)
        if (visible(source.CellRange(b, c))) cell_visible_[b] |= 1ull << c;
    }
  }
}

// AnyVisible reads only which entries have α > 0 and where the table's value range puts a
// value, so equal keys give equal answers for every region.
bool Visibility::Matches(const VolumeSource& source, const BakedTransferFunction& table,
                         bool skipping) const {
  if (&source != source_ || skipping != skipping_) return false;
  if (!skipping) return true;
  return table.vmin() == vmin_ && table.vmax() == vmax_ &&
         VisibleEntries(table) == visible_entries_;
}

Scene::Scene(const VolumeSource& source, const RenderRequest& request,
             std::shared_ptr<const Visibility> reuse)
    : source_(source),
      request_((ValidateRequest(request), request)),
      camera_(request.camera, source.dims(), source.spacing(), request.width, request.height),
      table_(request.tf, source.value_range().min, source.value_range().max, request.step),
      delta_(SampleDelta(request.step, source.spacing())) {
  if (reuse && reuse->Matches(source, table_, request_.skipping))
    visibility_ = std::move(reuse);
  else
    visibility_ = std::make_shared<const Visibility>(source, table_, request_.skipping);
  vis_ = visibility_.get();
}

struct TileWorker::Impl {
  Impl(const Scene& sc, SourceThread* shared)
      : scene(sc),
        source(sc.source()),
        owned_thread(shared ? nullptr : sc.source().OpenThread(sc.request().cell_cache_bytes)),
        thread(shared ? shared : owned_thread.get()),
        vpv(sc.source().values_per_voxel()),
        n(sc.source().dims()),
        s(sc.source().spacing()) {
    bc = source.block_counts();
    cell_grid = {bc[0] * 4, bc[1] * 4, bc[2] * 4};
    box_hi = camera().box_max();
    for (int a = 0; a < 3; ++a) top[a] = static_cast<double>(n[a] - 1);
    narrow = n[0] <= INT32_MAX && n[1] <= INT32_MAX && n[2] <= INT32_MAX;
    // The thread's bricks outlive this worker: later frames and jobs of the source reuse them.
    const size_t slots = 4096;
    BrickCache& cache = thread->bricks();
    if (cache.keys.empty()) {
      cache.keys.assign(slots + 8, -1);  // + a private slot per packet lane
      cache.values.reset(new float[(slots + 8) * kBrickVoxels * vpv]);  // set when assembled
    }
    keys = cache.keys.data();
    bricks = cache.values.get();
    mask = slots - 1;
    ert_enabled = sc.request().ert < 1.0;
    if (sc.request().track_visible_cells)
      visible.assign(static_cast<size_t>(bc[0] * bc[1] * bc[2]), 0);
    shading = sc.request().tf.shading();
    packets = ZC_RENDER_PACKETS && vpv == 1 && !shading.enabled && visible.empty() && narrow;
  }

  const Camera& camera() const { return scene.camera(); }

  // Sample position → clamped voxel coordinates: base voxel and fractions (DESIGN §3).
  void VoxelCoords(const Vec3d& p, int64_t* base, float* frac) const {
    for (int a = 0; a < 3; ++a) kernels::SplitAxis(p[a] / s[a] - 0.5, top[a], &base[a], &frac[a]);
  }

  // Per ray, voxel coordinates of sample k are q0 + k·dq (q = p/s − ½ with p = o + k·Δ·ω,
  // rearranged to avoid a division per sample; equal to DESIGN §3 up to rounding).
  struct RayCoords {
    double q0[3], dq[3];
  };
  RayCoords CoordsOf(const Ray& ray) const {
    RayCoords rc;
    for (int a = 0; a < 3; ++a) {
      rc.q0[a] = ray.origin[a] / s[a] - 0.5;
      rc.dq[a] = ray.dir[a] * scene.delta() / s[a];
    }
    return rc;
  }
  __attribute__((always_inline)) void SampleCoords(const RayCoords& rc, int64_t k, int64_t* base,
                                                   float* frac) const {
#if ZC_RENDER_SSE2
    if (narrow) return kernels::Split3Sse2(rc.q0, rc.dq, top, k, base, frac);
#endif
    kernels::Split3Scalar(rc.q0, rc.dq, top, k, base, frac);
  }

  __attribute__((always_inline)) const float* Brick(int64_t cx, int64_t cy, int64_t cz) {
    const int64_t key = cx + cell_grid[0] * (cy + cell_grid[1] * cz);
    if (key == last_key) return last_brick;
    uint64_t h = static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull;
    const size_t slot = static_cast<size_t>(h >> 40) & mask;
    float* brick = bricks + slot * kBrickVoxels * vpv;
    if (keys[slot] != key) {
      ++counters.bricks_assembled;
      keys[slot] = -1;  // a cell fetch that throws must not leave a half-written brick named
      Assemble(cx, cy, cz, brick);
      keys[slot] = key;
    }
    last_key = key;
    last_brick = brick;
    return brick;
  }

  // The scalar path's current cell and last brick looked up are no longer trusted.
  void ForgetCurrentBrick() {
    cur_cell_xyz[0] = cur_cell_xyz[1] = cur_cell_xyz[2] = -1;
    last_key = -1;
  }

  // Fills a 5³ brick of voxels (4cx..4cx+4, ...) clamped to the volume, from ≤ 8 cells.
  __attribute__((noinline)) void Assemble(int64_t cx, int64_t cy, int64_t cz, float* brick) {
    const int64_t c[3] = {cx, cy, cz};
    int64_t voxel[3][kBrickEdge];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < kBrickEdge; ++b) voxel[a][b] = std::min(4 * c[a] + b, n[a] - 1);
    const float scale = source.value_scale(), offset = source.value_offset();
    // Per axis, brick coordinates [0, split) come from the first cell, [split, 5) from the next.
    int split[3];
    for (int a = 0; a < 3; ++a) {
      split[a] = kBrickEdge;
      for (int b = 0; b < kBrickEdge; ++b)
        if ((voxel[a][b] >> 2) != (voxel[a][0] >> 2)) {
          split[a] = b;
          break;
        }
    }
    for (int dz = 0; dz < 2; ++dz)
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const int bx0 = dx ? split[0] : 0, bx1 = dx ? kBrickEdge : split[0];
          const int by0 = dy ? split[1] : 0, by1 = dy ? kBrickEdge : split[1];
          const int bz0 = dz ? split[2] : 0, bz1 = dz ? kBrickEdge : split[2];
          if (bx0 >= bx1 || by0 >= by1 || bz0 >= bz1) continue;
          const int64_t vx = voxel[0][bx0], vy = voxel[1][by0], vz = voxel[2][bz0];
          const int64_t block = (vx >> 4) + (n_blocks_x()) * ((vy >> 4) + n_blocks_y() * (vz >> 4));
          const int cell =
              codec::CellIndex(static_cast<int>((vx >> 2) & 3), static_cast<int>((vy >> 2) & 3),
                               static_cast<int>((vz >> 2) & 3));
          const float* values = thread->Cell(block, cell);
          for (int bz = bz0; bz < bz1; ++bz)
            for (int by = by0; by < by1; ++by)
              for (int bx = bx0; bx < bx1; ++bx) {
                const int local = static_cast<int>((voxel[0][bx] & 3) + 4 * (voxel[1][by] & 3) +
                                                   16 * (voxel[2][bz] & 3));
                float* out = brick + (bx + kBrickEdge * (by + kBrickEdge * bz)) * vpv;
                const float* in = values + local * vpv;
                for (int ch = 0; ch + 1 < vpv; ++ch) out[ch] = in[ch];
                out[vpv - 1] = in[vpv - 1] * scale + offset;
              }
        }
  }
  int64_t n_blocks_x() const {
    return cell_grid[0] / 4;
  }
  int64_t n_blocks_y() const {
    return cell_grid[1] / 4;
  }

  // Trilinear interpolation of channel `ch` at a base voxel and fractions.
  float Interpolate(const int64_t* base, const float* f, int ch) {
    const float* b = Brick(base[0] >> 2, base[1] >> 2, base[2] >> 2);
    const int lx = static_cast<int>(base[0] & 3), ly = static_cast<int>(base[1] & 3),
              lz = static_cast<int>(base[2] & 3);
    const float* p = b + (lx + kBrickEdge * (ly + kBrickEdge * lz)) * vpv + ch;
    return vpv == 1 ? Trilinear<1>(p, f) : Trilinear<4>(p, f);
  }

  float ValueAt(const Vec3d& p) {
    int64_t base[3];
    float f[3];
    VoxelCoords(p, base, f);
    return Interpolate(base, f, vpv - 1);
  }

  // Largest k' ≥ k (≤ last) whose base voxel stays in [lo, hi) on every axis, given that k's
  // does. Base voxels move monotonically along a ray, so the samples inside are k..k' and a
  // search on the very coordinates the sampler computes is exact. Where the ray's q0 + k·dq
  // meets the region's faces gives the answer to within a sample or two: the predicate checks
  // it and the step next to it (a gallop and bisection take over should it be further off).
  int64_t RegionEnd(const RayCoords& rc, int64_t k, int64_t last, const int64_t* lo,
                    const int64_t* hi) const {
    auto inside = [&](int64_t kk) {
      int64_t base[3];
      float f[3];
      SampleCoords(rc, kk, base, f);
      return base[0] >= lo[0] && base[0] < hi[0] && base[1] >= lo[1] && base[1] < hi[1] &&
             base[2] >= lo[2] && base[2] < hi[2];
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
    // The first crossing of a face the base voxel can cross (clamping keeps it in [0, top]).
    double cross = static_cast<double>(last);
    for (int a = 0; a < 3; ++a) {
      const double d = rc.dq[a];
      if (d > 0 && static_cast<double>(hi[a]) <= top[a])
        cross = std::min(cross, (static_cast<double>(hi[a]) - rc.q0[a]) / d);
      else if (d < 0 && lo[a] > 0)
        cross = std::min(cross, (static_cast<double>(lo[a]) - rc.q0[a]) / d);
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

  void RenderPixel(int x, int y, float* out) {
    if (vpv == 1)
      RenderRay<1>(x, y, out);
    else
      RenderRay<4>(x, y, out);
  }

  // Trilinear interpolation of the classification value (the last of kVpv per voxel) at p.
  template <int kVpv>
  __attribute__((always_inline)) static float ClassValue(const float* p, const float* f) {
    if constexpr (kVpv == 1) {
#if ZC_RENDER_SSE2
      return kernels::TrilinearSse2(p, f);
#else
      return kernels::TrilinearScalar(p, f);
#endif
    } else {
      return Trilinear<kVpv>(p + kVpv - 1, f);
    }
  }
  template <int kVpv>
  __attribute__((always_inline)) static float Trilinear(const float* p, const float* f) {
    constexpr int sx = kVpv, sy = kBrickEdge * kVpv, sz = kBrickEdge * kBrickEdge * kVpv;
    const float c00 = p[0] + (p[sx] - p[0]) * f[0];
    const float c10 = p[sy] + (p[sy + sx] - p[sy]) * f[0];
    const float c01 = p[sz] + (p[sz + sx] - p[sz]) * f[0];
    const float c11 = p[sz + sy] + (p[sz + sy + sx] - p[sz + sy]) * f[0];
    const float c0 = c00 + (c10 - c00) * f[1];
    const float c1 = c01 + (c11 - c01) * f[1];
    return c0 + (c1 - c0) * f[2];
  }

  // Front-to-back sums C (r, g, b) and A of one ray.
  struct Accum {
#if ZC_RENDER_SSE2
    __m128 rgb = _mm_setzero_ps();  // lanes r, g, b (the fourth is unused)
#else
    float rgb[3] = {0, 0, 0};
#endif
    float a = 0;
  };

  // Composites one classified sample: w = (1 − A)·α′, C += w·rgb, A += w (DESIGN §3). With
  // α′ = 0, w = 0 leaves every sum as it was.
#if ZC_RENDER_SSE2
  __attribute__((always_inline)) static void Composite(Accum* acc, __m128 rgba, float alpha) {
    const float w = (1.0f - acc->a) * alpha;
    acc->rgb = _mm_add_ps(acc->rgb, _mm_mul_ps(_mm_set1_ps(w), rgba));
    acc->a += w;
  }
#else
  __attribute__((always_inline)) static void Composite(Accum* acc, const float* rgba, float alpha) {
    const float w = (1.0f - acc->a) * alpha;
    for (int i = 0; i < 3; ++i) acc->rgb[i] += w * rgba[i];
    acc->a += w;
  }
#endif

  // Ray k-th sample's cell (cx, cy, cz) entered: returns 0 when it is visible, else the log2
  // edge of the invisible region (block 4, supercell 3, cell 2) it lies in; block and cell out.
  int InvisibleShift(int64_t cx, int64_t cy, int64_t cz, int64_t* block, int* cell) const {
    *block = (cx >> 2) + bc[0] * ((cy >> 2) + bc[1] * (cz >> 2));
    *cell = codec::CellIndex(static_cast<int>(cx & 3), static_cast<int>(cy & 3),
                             static_cast<int>(cz & 3));
    if (!scene.BlockVisible(*block)) return 4;
    if (!scene.SupercellVisible(*block, *cell >> 3)) return 3;
    if (!scene.CellVisible(*block, *cell)) return 2;
    return 0;
  }

  // The last sample index ≥ k of the invisible region of edge 2^shift holding sample k's base.
  int64_t SkipEnd(const RayCoords& rc, int64_t k, int64_t last, const int64_t* base,
                  int shift) const {
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = (base[a] >> shift) << shift;
      hi[a] = lo[a] + (int64_t{1} << shift);
    }
    return RegionEnd(rc, k, last, lo, hi);
  }

  // Writes a ray's pixel from its sums: C + (1 − A)·background, or C and A with --alpha.
  void Finish(float cr, float cg, float cb, float ca, float* out) const {
    const auto& bg = scene.request().background;
    if (scene.request().alpha) {
      out[0] = cr;
      out[1] = cg;
      out[2] = cb;
      out[3] = ca;
    } else {
      out[0] = cr + (1.0f - ca) * bg[0];
      out[1] = cg + (1.0f - ca) * bg[1];
      out[2] = cb + (1.0f - ca) * bg[2];
    }
  }

  // One ray, DESIGN §3: samples k in the box, front to back. `cur_*` is the cell of the last
  // sample taken and its brick; a sample in another cell first asks the visibility masks and
  // skips the invisible region it entered (exactly: RegionEnd uses the sampler's coordinates).
  template <int kVpv>
  void RenderRay(int x, int y, float* out) {
    const Ray ray = camera().PixelRay(x, y);
    const SampleRange range = SampleIndexRange(ray, camera().box_min(), box_hi, scene.delta());
    const BakedTransferFunction::View table = scene.table().view();
    const float ert = ert_enabled ? static_cast<float>(scene.request().ert) : INFINITY;
    const RayCoords rc = CoordsOf(ray);
    // The plain path composites transparent samples too (w = 0 leaves every sum as it was):
    // no branch on the data to mispredict.
    const bool plain = kVpv == 1 && !shading.enabled && visible.empty();
    uint64_t samples = 0, skipped = 0;
    Accum acc;
    for (int64_t k = range.first; k <= range.last; ++k) {
      int64_t base[3];
      float f[3];
      SampleCoords(rc, k, base, f);
      const int64_t cx = base[0] >> 2, cy = base[1] >> 2, cz = base[2] >> 2;
      if (cx != cur_cell_xyz[0] || cy != cur_cell_xyz[1] || cz != cur_cell_xyz[2]) {
        int64_t block;
        int cell;
        if (const int shift = InvisibleShift(cx, cy, cz, &block, &cell)) {
          const int64_t end = SkipEnd(rc, k, range.last, base, shift);
          skipped += static_cast<uint64_t>(end - k + 1);
          k = end;
          continue;
        }
        cur_cell_xyz[0] = cx;
        cur_cell_xyz[1] = cy;
        cur_cell_xyz[2] = cz;
        cur_block = block;
        cur_cell = cell;
        cur_brick = Brick(cx, cy, cz);
      }
      ++samples;
      const float* p =
          cur_brick +
          ((base[0] & 3) + kBrickEdge * ((base[1] & 3) + kBrickEdge * (base[2] & 3))) * kVpv;
      float tf_f;
      const Rgba* entry = table.Entry(ClassValue<kVpv>(p, f), &tf_f);
#if ZC_RENDER_SSE2
      __m128 c = kernels::LerpRgbaSse2(&entry[0].r, &entry[1].r, tf_f);
      const float alpha = _mm_cvtss_f32(_mm_shuffle_ps(c, c, _MM_SHUFFLE(3, 3, 3, 3)));
#else
      float c[4];
      kernels::LerpRgbaScalar(&entry[0].r, &entry[1].r, tf_f, c);
      const float alpha = c[3];
#endif
      if (!plain) {
        if (!(alpha > 0.0f)) continue;
        if (!visible.empty()) visible[cur_block] |= 1ull << cur_cell;
        float rgb[4];
#if ZC_RENDER_SSE2
        _mm_storeu_ps(rgb, c);
#else
        for (int i = 0; i < 4; ++i) rgb[i] = c[i];
#endif
        if constexpr (kVpv == 4)
          for (int ch = 0; ch < 3; ++ch) rgb[ch] = Trilinear<4>(p + ch, f) * (1.0f / 255.0f);
        if (shading.enabled) {
          Shade(SamplePoint(ray, k, scene.delta()), ray.dir, &rgb[0], &rgb[1], &rgb[2]);
          cur_brick = Brick(cx, cy, cz);  // the gradient's bricks may have evicted it
        }
#if ZC_RENDER_SSE2
        c = _mm_loadu_ps(rgb);
#else
        for (int i = 0; i < 3; ++i) c[i] = rgb[i];
#endif
      }
      Composite(&acc, c, alpha);
      if (acc.a >= ert) {
        ++counters.rays_terminated;
        break;
      }
    }
    counters.samples += samples;
    counters.samples_skipped += skipped;
#if ZC_RENDER_SSE2
    alignas(16) float rgb[4];
    _mm_store_ps(rgb, acc.rgb);
#else
    const float* rgb = acc.rgb;
#endif
    Finish(rgb[0], rgb[1], rgb[2], acc.a, out);
  }

#if ZC_RENDER_PACKETS
  // Eight rays in SSE lanes (two vectors of four), for the plain path (one value per voxel, no
  // shading, no visible-cell tracking, narrow dimensions). Every lane performs exactly RenderRay's
  // operations on its own ray, in the same order — only several rays share an instruction — so each
  // pixel has the scalar path's bits. The lanes step through k together; a lane takes sample k when
  // k is in its range and not inside a region it skips; a lane that enters another cell asks the
  // visibility masks alone (the same InvisibleShift/SkipEnd as RenderRay).
  static constexpr int kHalves = 1;  // SSE vectors of four lanes per packet
  static constexpr int kLanes = 4 * kHalves;

  // The brick of cell (cx, cy, cz) for lane l, never evicting a brick another lane reads: on a
  // miss whose slot another lane holds, the lane's private slot (after the cache's) takes it.
  const float* LaneBrick(int l, int64_t cx, int64_t cy, int64_t cz) {
    const int64_t key = cx + cell_grid[0] * (cy + cell_grid[1] * cz);
    const uint64_t h = static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull;
    size_t slot = static_cast<size_t>(h >> 40) & mask;
    if (keys[slot] != key) {
      for (int j = 0; j < kLanes; ++j)
        if (j != l && lane_slot[j] == slot) slot = mask + 1 + static_cast<size_t>(l);
      ++counters.bricks_assembled;
      keys[slot] = -1;
      Assemble(cx, cy, cz, bricks + slot * kBrickVoxels);
      keys[slot] = key;
    }
    lane_slot[l] = slot;
    return bricks + slot * kBrickVoxels;
  }

  void RenderPacket(int x0, int y, int lanes, float* out, int channels) {
    constexpr int H = kHalves;
    const BakedTransferFunction::View table = scene.table().view();
    const float ert = ert_enabled ? static_cast<float>(scene.request().ert) : INFINITY;
    RayCoords rc[kLanes];
    int64_t next[kLanes], last[kLanes];  // a lane takes samples next..last
    const float* brick[kLanes];          // the current cell's brick
    const float* ptr[kLanes];            // what the lane reads this step: brick or kZeroBrick
    unsigned live = 0;                   // lanes with samples left
    alignas(16) double q0[3][kLanes], dq[3][kLanes];
    for (int l = 0; l < kLanes; ++l) {
      next[l] = 0;
      last[l] = -1;
      if (l < lanes) {
        const Ray ray = camera().PixelRay(x0 + l, y);
        const SampleRange range = SampleIndexRange(ray, camera().box_min(), box_hi, scene.delta());
        rc[l] = CoordsOf(ray);
        next[l] = range.first;
        last[l] = range.last;
        if (range.first <= range.last) live |= 1u << l;
      } else {
        rc[l] = rc[0];
      }
      for (int a = 0; a < 3; ++a) {
        q0[a][l] = rc[l].q0[a];
        dq[a][l] = rc[l].dq[a];
      }
      brick[l] = ptr[l] = kZeroBrick;
      lane_slot[l] = SIZE_MAX;
    }
    const __m128d zero_d = _mm_setzero_pd();
    __m128d top_d[3];
    __m128i cur_v[3][H];  // per axis, the lanes' current cells (-1: none)
    for (int a = 0; a < 3; ++a) {
      top_d[a] = _mm_set1_pd(top[a]);
      for (int h = 0; h < H; ++h) cur_v[a][h] = _mm_set1_epi32(-1);
    }
    __m128 acc_r[H], acc_g[H], acc_b[H], acc_a[H];
    for (int h = 0; h < H; ++h) acc_r[h] = acc_g[h] = acc_b[h] = acc_a[h] = _mm_setzero_ps();
    const __m128 one = _mm_set1_ps(1.0f), ert_v = _mm_set1_ps(ert);
    const __m128 vmin_v = _mm_set1_ps(table.vmin_f), inv_v = _mm_set1_ps(table.inv_width);
    const __m128 entries_f_v = _mm_set1_ps(table.entries_f);
    const __m128i entries_max = _mm_set1_epi32(table.entries - 1);
    const __m128i lane_bits = _mm_set_epi32(8, 4, 2, 1), three = _mm_set1_epi32(3);
    // Half h's four lanes of a lane bitmask, as a vector mask.
    const auto half_mask = [&](unsigned bits, int h) {
      return _mm_cmpeq_epi32(
          _mm_and_si128(_mm_set1_epi32(static_cast<int>(bits >> (4 * h))), lane_bits), lane_bits);
    };
    uint64_t samples = 0, skipped = 0;
    unsigned act = 0;  // lanes taking sample k
    // The lanes change only at events: a lane's range starts or ends, a skip ends (the next
    // k ≥ event re-derives them), a skip starts or ERT stops a lane (handled where they happen).
    int64_t k = INT64_MAX, event = INT64_MIN;
    for (int l = 0; l < kLanes; ++l)
      if (live >> l & 1) k = std::min(k, next[l]);
    const auto set_act = [&](unsigned bits) {
      act = bits;
      for (int l = 0; l < kLanes; ++l) ptr[l] = (act >> l & 1) ? brick[l] : kZeroBrick;
    };
    while (live) {
      if (k >= event) {
        for (int l = 0; l < kLanes; ++l)
          if ((live >> l & 1) && k > last[l]) live &= ~(1u << l);
        if (!live) break;
        unsigned bits = 0;
        event = INT64_MAX;
        int64_t resume = INT64_MAX;
        for (int l = 0; l < kLanes; ++l) {
          if (!(live >> l & 1)) continue;
          if (next[l] <= k) {
            bits |= 1u << l;
            event = std::min(event, last[l] + 1);
          } else {
            event = std::min(event, next[l]);
            resume = std::min(resume, next[l]);
          }
        }
        set_act(bits);
        if (!bits) {  // every live lane skips: jump to the first that resumes
          k = resume;
          continue;
        }
      }
      // Coordinates of sample k, Split3Sse2's operations on lane pairs.
      const __m128d kd = _mm_set1_pd(static_cast<double>(k));
      __m128i base_v[3][H], cell_v[3][H];
      __m128 frac_v[3][H];
      for (int a = 0; a < 3; ++a)
        for (int h = 0; h < H; ++h) {
          const double* q = &q0[a][4 * h];
          const double* d = &dq[a][4 * h];
          __m128d lo = _mm_add_pd(_mm_load_pd(q), _mm_mul_pd(kd, _mm_load_pd(d)));
          __m128d hi = _mm_add_pd(_mm_load_pd(q + 2), _mm_mul_pd(kd, _mm_load_pd(d + 2)));
          lo = _mm_min_pd(top_d[a], _mm_max_pd(zero_d, lo));
          hi = _mm_min_pd(top_d[a], _mm_max_pd(zero_d, hi));
          const __m128i ilo = _mm_cvttpd_epi32(lo), ihi = _mm_cvttpd_epi32(hi);
          base_v[a][h] = _mm_unpacklo_epi64(ilo, ihi);
          cell_v[a][h] = _mm_srai_epi32(base_v[a][h], 2);
          frac_v[a][h] = _mm_movelh_ps(_mm_cvtpd_ps(_mm_sub_pd(lo, _mm_cvtepi32_pd(ilo))),
                                       _mm_cvtpd_ps(_mm_sub_pd(hi, _mm_cvtepi32_pd(ihi))));
        }
      // Lanes that entered another cell: visibility, then skip or fetch the brick.
      unsigned same_bits = 0;
      for (int h = 0; h < H; ++h) {
        __m128i same = _mm_set1_epi32(-1);
        for (int a = 0; a < 3; ++a)
          same = _mm_and_si128(same, _mm_cmpeq_epi32(cell_v[a][h], cur_v[a][h]));
        same_bits |= static_cast<unsigned>(_mm_movemask_ps(_mm_castsi128_ps(same))) << (4 * h);
      }
      if (unsigned changed = ~same_bits & act) {
        alignas(16) int32_t base[3][kLanes];
        for (int a = 0; a < 3; ++a)
          for (int h = 0; h < H; ++h)
            _mm_store_si128(reinterpret_cast<__m128i*>(&base[a][4 * h]), base_v[a][h]);
        unsigned entered = 0;  // lanes whose new cell is visible
        for (; changed; changed &= changed - 1) {
          const int l = std::countr_zero(changed);
          const int64_t cx = base[0][l] >> 2, cy = base[1][l] >> 2, cz = base[2][l] >> 2;
          int64_t block;
          int cell;
          if (const int shift = InvisibleShift(cx, cy, cz, &block, &cell)) {
            const int64_t b64[3] = {base[0][l], base[1][l], base[2][l]};
            const int64_t end = SkipEnd(rc[l], k, last[l], b64, shift);
            skipped += static_cast<uint64_t>(end - k + 1);
            next[l] = end + 1;
            if (next[l] > last[l])
              live &= ~(1u << l);
            else
              event = std::min(event, next[l]);
            act &= ~(1u << l);
            ptr[l] = kZeroBrick;
            continue;
          }
          entered |= 1u << l;
          brick[l] = ptr[l] = LaneBrick(l, cx, cy, cz);
        }
        // Their cells become current, in registers (no stores into a vector read next step).
        for (int h = 0; h < H; ++h) {
          const __m128i m = half_mask(entered, h);
          for (int a = 0; a < 3; ++a) cur_v[a][h] = _mm_blendv_epi8(cur_v[a][h], cell_v[a][h], m);
        }
        if (!act) {
          ++k;
          event = std::min(event, k);  // re-derive the lanes at the next step
          continue;
        }
      }
      samples += static_cast<uint64_t>(std::popcount(act));
      for (int h = 0; h < H; ++h) {
        // Brick offsets (bx & 3) + 5·((by & 3) + 5·(bz & 3)); idle lanes read the zero brick.
        const __m128i ox = _mm_and_si128(base_v[0][h], three),
                      oy = _mm_and_si128(base_v[1][h], three),
                      oz = _mm_and_si128(base_v[2][h], three);
        const __m128i yz = _mm_add_epi32(oy, _mm_add_epi32(_mm_slli_epi32(oz, 2), oz));
        const __m128i off = _mm_add_epi32(ox, _mm_add_epi32(_mm_slli_epi32(yz, 2), yz));
        alignas(16) int32_t offs[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(offs), off);
        __m128 v1[4], v2[4];
        for (int i = 0; i < 4; ++i) {
          const float* p = ptr[4 * h + i] + offs[i];
          constexpr int sy = kBrickEdge, sz = kBrickEdge * kBrickEdge;
          v1[i] = _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(p)),
                               reinterpret_cast<const __m64*>(p + sy));
          v2[i] =
              _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(p + sz)),
                           reinterpret_cast<const __m64*>(p + sz + sy));
        }
        // Transposed: corner vectors across lanes (p0, p1, psy, psy1) and (psz … pszy1).
        _MM_TRANSPOSE4_PS(v1[0], v1[1], v1[2], v1[3]);
        _MM_TRANSPOSE4_PS(v2[0], v2[1], v2[2], v2[3]);
        const __m128 fx = frac_v[0][h], fy = frac_v[1][h], fz = frac_v[2][h];
        const __m128 c00 = _mm_add_ps(v1[0], _mm_mul_ps(_mm_sub_ps(v1[1], v1[0]), fx));
        const __m128 c10 = _mm_add_ps(v1[2], _mm_mul_ps(_mm_sub_ps(v1[3], v1[2]), fx));
        const __m128 c01 = _mm_add_ps(v2[0], _mm_mul_ps(_mm_sub_ps(v2[1], v2[0]), fx));
        const __m128 c11 = _mm_add_ps(v2[2], _mm_mul_ps(_mm_sub_ps(v2[3], v2[2]), fx));
        const __m128 c0 = _mm_add_ps(c00, _mm_mul_ps(_mm_sub_ps(c10, c00), fy));
        const __m128 c1 = _mm_add_ps(c01, _mm_mul_ps(_mm_sub_ps(c11, c01), fy));
        const __m128 value = _mm_add_ps(c0, _mm_mul_ps(_mm_sub_ps(c1, c0), fz));
        // The table's Position and Entry (BakedTransferFunction::View), lane by lane the same.
        __m128 pos = _mm_mul_ps(_mm_sub_ps(value, vmin_v), inv_v);
        pos = _mm_and_ps(pos, _mm_cmpge_ps(pos, _mm_setzero_ps()));  // !(p >= 0) → 0, NaN too
        pos = _mm_min_ps(entries_f_v, pos);
        const __m128i idx = _mm_min_epi32(_mm_cvttps_epi32(pos), entries_max);
        const __m128 tf_f = _mm_sub_ps(pos, _mm_cvtepi32_ps(idx));
        alignas(16) int32_t idxs[4];
        alignas(16) float tfs[4];
        _mm_store_si128(reinterpret_cast<__m128i*>(idxs), idx);
        _mm_store_ps(tfs, tf_f);
        __m128 c[4];
        for (int i = 0; i < 4; ++i) {
          const Rgba* e = table.table + idxs[i];
          c[i] = kernels::LerpRgbaSse2(&e[0].r, &e[1].r, tfs[i]);
        }
        _MM_TRANSPOSE4_PS(c[0], c[1], c[2], c[3]);  // now r, g, b, α across lanes
        // Composite (w = 0 on idle lanes leaves their sums as they are).
        const __m128 w = _mm_and_ps(_mm_mul_ps(_mm_sub_ps(one, acc_a[h]), c[3]),
                                    _mm_castsi128_ps(half_mask(act, h)));
        acc_r[h] = _mm_add_ps(acc_r[h], _mm_mul_ps(w, c[0]));
        acc_g[h] = _mm_add_ps(acc_g[h], _mm_mul_ps(w, c[1]));
        acc_b[h] = _mm_add_ps(acc_b[h], _mm_mul_ps(w, c[2]));
        acc_a[h] = _mm_add_ps(acc_a[h], w);
      }
      unsigned stop = 0;
      for (int h = 0; h < H; ++h)
        stop |= static_cast<unsigned>(_mm_movemask_ps(_mm_cmpge_ps(acc_a[h], ert_v))) << (4 * h);
      if ((stop &= act)) {
        counters.rays_terminated += static_cast<uint64_t>(std::popcount(stop));
        live &= ~stop;
        set_act(act & ~stop);
      }
      ++k;
    }
    counters.samples += samples;
    counters.samples_skipped += skipped;
    ForgetCurrentBrick();  // the scalar path's: the lanes' bricks may have replaced it
    alignas(16) float r[kLanes], g[kLanes], b[kLanes], a[kLanes];
    for (int h = 0; h < H; ++h) {
      _mm_store_ps(r + 4 * h, acc_r[h]);
      _mm_store_ps(g + 4 * h, acc_g[h]);
      _mm_store_ps(b + 4 * h, acc_b[h]);
      _mm_store_ps(a + 4 * h, acc_a[h]);
    }
    for (int l = 0; l < lanes; ++l) Finish(r[l], g[l], b[l], a[l], out + l * channels);
  }
#endif

  // Two-sided Blinn–Phong with a headlight (DESIGN §3): light and eye along −ω, so h = −ω.
  void Shade(const Vec3d& p, const Vec3d& dir, float* r, float* g, float* b) {
    float grad[3];
    for (int a = 0; a < 3; ++a) {
      Vec3d plus = p, minus = p;
      plus[a] += s[a];
      minus[a] -= s[a];
      grad[a] =
          static_cast<float>((static_cast<double>(ValueAt(plus)) - ValueAt(minus)) / (2.0 * s[a]));
    }
    const float len = std::sqrt(grad[0] * grad[0] + grad[1] * grad[1] + grad[2] * grad[2]);
    if (!(len > 0.0f) || !std::isfinite(len)) return;  // zero gradient: unshaded
    const float ndotl =
        std::abs((grad[0] * static_cast<float>(dir.x) + grad[1] * static_cast<float>(dir.y) +
                  grad[2] * static_cast<float>(dir.z)) /
                 len);
    const float diffuse =
        static_cast<float>(shading.ambient) + static_cast<float>(shading.diffuse) * ndotl;
    const float spec =
        static_cast<float>(shading.specular) * PowShininess(ndotl, shading.shininess);
    *r = std::clamp(*r * diffuse + spec, 0.0f, 1.0f);
    *g = std::clamp(*g * diffuse + spec, 0.0f, 1.0f);
    *b = std::clamp(*b * diffuse + spec, 0.0f, 1.0f);
  }

  const Scene& scene;
  const VolumeSource& source;
  std::unique_ptr<SourceThread> owned_thread;
  SourceThread* thread;
  int vpv;
  std::array<int64_t, 3> n;
  std::array<double, 3> s;
  std::array<int64_t, 3> cell_grid{};
  Vec3d box_hi;
  int64_t* keys = nullptr;  // the thread's BrickCache
  float* bricks = nullptr;
  size_t mask = 0;
  int64_t last_key = -1;
  const float* last_brick = nullptr;
  bool packets = false;      // RenderPacket serves this scene (see there)
  size_t lane_slot[8] = {};  // RenderPacket's lanes: the brick slot each reads
  std::array<int64_t, 3> bc{};
  double top[3] = {0, 0, 0};  // n − 1 per axis: the clamp of voxel coordinates
  bool narrow = true;         // every dimension fits the 32-bit conversion of Split3Sse2
  int64_t cur_cell_xyz[3] = {-1, -1, -1}, cur_block = 0;
  int cur_cell = 0;
  const float* cur_brick = nullptr;
  bool ert_enabled = true;
  ShadingParams shading;
  TileCounters counters;
  std::vector<uint64_t> visible;
};

TileWorker::TileWorker(const Scene& scene) : TileWorker(scene, nullptr) {}
TileWorker::TileWorker(const Scene& scene, SourceThread* shared_cells)
    : impl_(std::make_unique<Impl>(scene, shared_cells)),
      taken_decoded_(impl_->thread->cells_decoded()),
      taken_hits_(impl_->thread->cell_hits()) {}
TileWorker::~TileWorker() = default;

void TileWorker::RenderTile(const TileRect& rect, float* pixels) {
  const int ch = impl_->scene.channels();
  impl_->ForgetCurrentBrick();  // another worker of the thread may have replaced it
  float px[4];
  for (int y = rect.y0; y < rect.y1; ++y) {
#if ZC_RENDER_PACKETS
    if (impl_->packets) {
      float* row = pixels + static_cast<size_t>(y - rect.y0) * rect.width() * ch;
      for (int x = rect.x0; x < rect.x1; x += Impl::kLanes)
        impl_->RenderPacket(x, y, std::min(Impl::kLanes, rect.x1 - x),
                            row + static_cast<size_t>(x - rect.x0) * ch, ch);
      continue;
    }
#endif
    for (int x = rect.x0; x < rect.x1; ++x) {
      impl_->RenderPixel(x, y, px);
      float* out = pixels + (static_cast<size_t>(y - rect.y0) * rect.width() + (x - rect.x0)) * ch;
      for (int c = 0; c < ch; ++c) out[c] = px[c];
    }
  }
}

const std::vector<uint64_t>& TileWorker::visible_cells() const {
  return impl_->visible;
}

TileCounters TileWorker::TakeCounters() {
  TileCounters c = impl_->counters;
  c.cells_decoded = impl_->thread->cells_decoded() - taken_decoded_;
  c.cache_hits = impl_->thread->cell_hits() - taken_hits_;
  taken_decoded_ = impl_->thread->cells_decoded();
  taken_hits_ = impl_->thread->cell_hits();
  impl_->counters = {};
  return c;
}

}  // namespace zc::render
