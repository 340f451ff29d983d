#include "common/render/ray_caster.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "common/codec/format.h"
#include "common/util/check.h"

namespace zc::render {
namespace {

constexpr int kBrickEdge = 5;  // a cell plus the +1 apron a trilinear sample reads
constexpr int kBrickVoxels = kBrickEdge * kBrickEdge * kBrickEdge;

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
    const auto bc = source.block_counts();
    cell_grid = {bc[0] * 4, bc[1] * 4, bc[2] * 4};
    box_hi = camera().box_max();
    const size_t slots = 4096;
    keys.assign(slots, -1);
    bricks.reset(new float[slots * kBrickVoxels * vpv]);  // uninitialized until assembled
    mask = slots - 1;
    ert_enabled = sc.request().ert < 1.0;
    if (sc.request().track_visible_cells)
      visible.assign(static_cast<size_t>(bc[0] * bc[1] * bc[2]), 0);
    shading = sc.request().tf.shading();
  }

  const Camera& camera() const { return scene.camera(); }

  // Sample position → clamped voxel coordinates: base voxel and fractions (DESIGN §3).
  // Voxel coordinate q on axis a → clamped base voxel and fraction (DESIGN §3).
  void Split(int a, double q, int64_t* base, float* frac) const {
    const double top = static_cast<double>(n[a] - 1);
    q = q < 0.0 ? 0.0 : (q > top ? top : q);
    int64_t i = static_cast<int64_t>(q);
    if (i > n[a] - 1) i = n[a] - 1;
    *base = i;
    *frac = static_cast<float>(q - static_cast<double>(i));
  }

  // Sample position → clamped voxel coordinates: base voxel and fractions.
  void VoxelCoords(const Vec3d& p, int64_t* base, float* frac) const {
    for (int a = 0; a < 3; ++a) Split(a, p[a] / s[a] - 0.5, &base[a], &frac[a]);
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
  void SampleCoords(const RayCoords& rc, int64_t k, int64_t* base, float* frac) const {
    const double kd = static_cast<double>(k);
    for (int a = 0; a < 3; ++a) Split(a, rc.q0[a] + kd * rc.dq[a], &base[a], &frac[a]);
  }

  __attribute__((always_inline)) const float* Brick(int64_t cx, int64_t cy, int64_t cz) {
    const int64_t key = cx + cell_grid[0] * (cy + cell_grid[1] * cz);
    if (key == last_key) return last_brick;
    uint64_t h = static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull;
    const size_t slot = static_cast<size_t>(h >> 40) & mask;
    float* brick = bricks.get() + slot * kBrickVoxels * vpv;
    if (keys[slot] != key) {
      ++counters.bricks_assembled;
      Assemble(cx, cy, cz, brick);
      keys[slot] = key;
    }
    last_key = key;
    last_brick = brick;
    return brick;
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
  int64_t n_blocks_x() const { return cell_grid[0] / 4; }
  int64_t n_blocks_y() const { return cell_grid[1] / 4; }

  // Trilinear interpolation of channel `ch` at a base voxel and fractions.
  __attribute__((always_inline)) float Interpolate(const int64_t* base, const float* f, int ch) {
    const float* b = Brick(base[0] >> 2, base[1] >> 2, base[2] >> 2);
    const int lx = static_cast<int>(base[0] & 3), ly = static_cast<int>(base[1] & 3),
              lz = static_cast<int>(base[2] & 3);
    const float* p = b + (lx + kBrickEdge * (ly + kBrickEdge * lz)) * vpv + ch;
    const int sx = vpv, sy = kBrickEdge * vpv, sz = kBrickEdge * kBrickEdge * vpv;
    const float c00 = p[0] + (p[sx] - p[0]) * f[0];
    const float c10 = p[sy] + (p[sy + sx] - p[sy]) * f[0];
    const float c01 = p[sz] + (p[sz + sx] - p[sz]) * f[0];
    const float c11 = p[sz + sy] + (p[sz + sy + sx] - p[sz + sy]) * f[0];
    const float c0 = c00 + (c10 - c00) * f[1];
    const float c1 = c01 + (c11 - c01) * f[1];
    return c0 + (c1 - c0) * f[2];
  }

  float ValueAt(const Vec3d& p) {
    int64_t base[3];
    float f[3];
    VoxelCoords(p, base, f);
    return Interpolate(base, f, vpv - 1);
  }

  // Largest k' ≥ k (≤ last) whose base voxel stays in [lo, hi) on every axis, given that k's
  // does. Base voxels move monotonically along a ray, so a galloping + binary search on the
  // very coordinates the sampler computes is exact.
  int64_t RegionEnd(const RayCoords& rc, int64_t k, int64_t last, const int64_t* lo,
                    const int64_t* hi) const {
    auto inside = [&](int64_t kk) {
      int64_t base[3];
      float f[3];
      SampleCoords(rc, kk, base, f);
      return base[0] >= lo[0] && base[0] < hi[0] && base[1] >= lo[1] && base[1] < hi[1] &&
             base[2] >= lo[2] && base[2] < hi[2];
    };
    int64_t good = k, step = 1;
    while (true) {
      const int64_t cand = good + step;
      if (cand > last || !inside(cand)) break;
      good = cand;
      step *= 2;
    }
    int64_t bad = std::min(good + step, last + 1);
    while (bad - good > 1) {
      const int64_t mid = good + (bad - good) / 2;
      if (inside(mid))
        good = mid;
      else
        bad = mid;
    }
    return good;
  }

  void RenderPixel(int x, int y, float* out) {
    const Ray ray = camera().PixelRay(x, y);
    const SampleRange range = SampleIndexRange(ray, camera().box_min(), box_hi, scene.delta());
    const BakedTransferFunction& table = scene.table();
    const double delta = scene.delta();
    const float ert = static_cast<float>(scene.request().ert);
    float cr = 0, cg = 0, cb = 0, ca = 0;
    const auto bc = source.block_counts();
    const RayCoords rc = CoordsOf(ray);
    for (int64_t k = range.first; k <= range.last; ++k) {
      int64_t base[3];
      float f[3];
      SampleCoords(rc, k, base, f);
      // Consecutive samples mostly stay in one cell: its visibility is checked once.
      const int64_t cell_key =
          (base[0] >> 2) + cell_grid[0] * ((base[1] >> 2) + cell_grid[1] * (base[2] >> 2));
      int64_t block = 0;
      int cell = 0;
      if (cell_key != last_visible_cell) {
        const int64_t bx = base[0] >> 4, by = base[1] >> 4, bz = base[2] >> 4;
        block = bx + bc[0] * (by + bc[1] * bz);
        cell = codec::CellIndex(static_cast<int>((base[0] >> 2) & 3),
                                static_cast<int>((base[1] >> 2) & 3),
                                static_cast<int>((base[2] >> 2) & 3));
        int64_t lo[3], hi[3];
        int shift = 0;
        if (!scene.BlockVisible(block))
          shift = 4;
        else if (!scene.SupercellVisible(block, cell >> 3))
          shift = 3;
        else if (!scene.CellVisible(block, cell))
          shift = 2;
        if (shift) {
          for (int a = 0; a < 3; ++a) {
            lo[a] = (base[a] >> shift) << shift;
            hi[a] = lo[a] + (int64_t{1} << shift);
          }
          const int64_t end = RegionEnd(rc, k, range.last, lo, hi);
          counters.samples_skipped += static_cast<uint64_t>(end - k + 1);
          k = end;
          continue;
        }
        last_visible_cell = cell_key;
        last_block = block;
        last_cell = cell;
      } else {
        block = last_block;
        cell = last_cell;
      }
      ++counters.samples;
      const float value = Interpolate(base, f, vpv - 1);
      const Rgba c = table.Lookup(value);
      if (!(c.a > 0.0f)) continue;
      if (!visible.empty()) visible[block] |= 1ull << cell;
      float r, g, b;
      if (vpv == 4) {
        r = Interpolate(base, f, 0) * (1.0f / 255.0f);
        g = Interpolate(base, f, 1) * (1.0f / 255.0f);
        b = Interpolate(base, f, 2) * (1.0f / 255.0f);
      } else {
        r = c.r;
        g = c.g;
        b = c.b;
      }
      if (shading.enabled) Shade(SamplePoint(ray, k, delta), ray.dir, &r, &g, &b);
      const float w = (1.0f - ca) * c.a;
      cr += w * r;
      cg += w * g;
      cb += w * b;
      ca += w;
      if (ert_enabled && ca >= ert) {
        ++counters.rays_terminated;
        break;
      }
    }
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
  std::vector<int64_t> keys;
  std::unique_ptr<float[]> bricks;
  size_t mask = 0;
  int64_t last_key = -1;
  const float* last_brick = nullptr;
  int64_t last_visible_cell = -1, last_block = 0;
  int last_cell = 0;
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
  float px[4];
  for (int y = rect.y0; y < rect.y1; ++y)
    for (int x = rect.x0; x < rect.x1; ++x) {
      impl_->RenderPixel(x, y, px);
      float* out = pixels + (static_cast<size_t>(y - rect.y0) * rect.width() + (x - rect.x0)) * ch;
      for (int c = 0; c < ch; ++c) out[c] = px[c];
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
