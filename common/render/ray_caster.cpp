#include "common/render/ray_caster.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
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
#if defined(__GNUC__) && defined(__x86_64__)
#define ZC_RENDER_AVX2 1  // compiled with a target attribute, used where the CPU has it
#include <immintrin.h>
#else
#define ZC_RENDER_AVX2 0
#endif
#else
#define ZC_RENDER_PACKETS 0
#endif
constexpr int kBrickVoxels = kBrickEdge * kBrickEdge * kBrickEdge;
std::atomic<int> g_max_packet_lanes{16};
std::atomic<int64_t> g_packet_index_span{INT32_MAX};

// A brick's 8 parts: part q = dx + 2·dy + 4·dz holds the voxels that come from cell
// (cx + dx, cy + dy, cz + dz): brick x in 0..3 (dx = 0) or 4 (dx = 1), and so on. A sample whose
// base voxel sits at local index 3 on the axes of pattern P = (lx = 3) + 2·(ly = 3) + 4·(lz = 3)
// reads the parts q ⊆ P: kPartsRead[P].
constexpr uint8_t kPartsRead[8] = {0x01, 0x03, 0x05, 0x0F, 0x11, 0x33, 0x55, 0xFF};
constexpr uint8_t kAllParts = 0xFF;
// The parts a sample with base voxel (bx, by, bz) reads.
constexpr unsigned PartsRead(int64_t bx, int64_t by, int64_t bz) {
  return kPartsRead[((bx & 3) == 3) | ((by & 3) == 3) << 1 | ((bz & 3) == 3) << 2];
}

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

int CpuPacketLanes() {
#if ZC_RENDER_AVX2
  static const bool avx512 =
      __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
      __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
  if (avx512) return 16;
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) return 8;
#endif
  return ZC_RENDER_PACKETS ? 4 : 1;
}

void SetMaxPacketLanes(int lanes) {
  g_max_packet_lanes = lanes;
}

void SetPacketIndexSpanForTesting(int64_t span) {
  g_packet_index_span = span;
}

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
  // A region whose every table entry is visible makes every region inside it visible (their
  // ranges lie in its range and are not empty), so those are not asked one by one; nor is a
  // cell's own range where the cheaper bound holding it is invisible. Same answers (test
  // VisibilityIsEachRegionsRangeAgainstTheTable). The Visible-Man-sized scene: 0.12 -> 0.07-0.09 s.
  auto all_visible = [&](ValueRange r) { return !skipping || table.AllVisible(r.min, r.max); };
  for (int64_t b = 0; b < nb; ++b) {
    const ValueRange br = source.BlockRange(b);
    if (!visible(br)) continue;
    block_visible_[b >> 6] |= 1ull << (b & 63);
    if (all_visible(br)) {
      supercell_visible_[b] = 0xff;
      cell_visible_[b] = ~uint64_t{0};
      continue;
    }
    for (int s = 0; s < 8; ++s) {
      const ValueRange sr = source.SupercellRange(b, s);
      if (!visible(sr)) continue;
      supercell_visible_[b] |= static_cast<uint8_t>(1u << s);
      if (all_visible(sr)) {
        cell_visible_[b] |= uint64_t{0xff} << (8 * s);
        continue;
      }
      for (int c = 8 * s; c < 8 * s + 8; ++c)
        if (visible(source.CellRangeBound(b, c)) && visible(source.CellRange(b, c)))
          cell_visible_[b] |= 1ull << c;
    }
  }
  const int64_t gx = bc[0] * 4, gy = bc[1] * 4;
  cell_shift_.resize(static_cast<size_t>(nb * 64));
  // Per block, its 16 rows of 4 cells along x, each one 4-byte store (byte i: cell x = i).
  for (int64_t b = 0; b < nb; ++b) {
    const int64_t bx = b % bc[0], by = b / bc[0] % bc[1], bz = b / bc[0] / bc[1];
    for (int lz = 0; lz < 4; ++lz)
      for (int ly = 0; ly < 4; ++ly) {
        uint8_t row[4];
        for (int lx = 0; lx < 4; ++lx) {
          const int c = codec::CellIndex(lx, ly, lz);
          row[lx] = static_cast<uint8_t>(!BlockVisible(b)               ? 4
                                         : !SupercellVisible(b, c >> 3) ? 3
                                         : !CellVisible(b, c)           ? 2
                                                                        : 0);
        }
        std::memcpy(
            &cell_shift_[static_cast<size_t>(4 * bx + gx * (4 * by + ly + gy * (4 * bz + lz)))],
            row, 4);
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
      camera_(request.camera, source.frame(), request.width, request.height),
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
        frame(sc.source().frame()) {
    thread->FrameStart();
    bc = source.block_counts();
    cell_grid = {bc[0] * 4, bc[1] * 4, bc[2] * 4};
    vox_lo = frame.voxel_box_min();
    vox_hi = frame.voxel_box_max();
    for (int a = 0; a < 3; ++a) top[a] = static_cast<double>(n[a] - 1);
    narrow = n[0] <= INT32_MAX && n[1] <= INT32_MAX && n[2] <= INT32_MAX;
    // The thread's bricks outlive this worker: later frames and jobs of the source reuse them.
    const size_t slots = 4096;
    BrickCache& cache = thread->bricks();
    if (cache.keys.empty()) {
      cache.keys.assign(slots + kMaxLanes, -1);  // + a private slot per packet lane
      cache.parts.assign(slots + kMaxLanes, 0);
      // Zeros until a brick is built (a packet's idle lane reads its last brick, parts not yet
      // filled included); after the slots, the zero brick that lanes read before their first.
      // Scalar: 1.96 MiB, one huge page (a first frame on one thread: 0.93x the time it took
      // in 4 KiB pages).
      const size_t floats = (slots + kMaxLanes) * kBrickVoxels * vpv;
      cache.values = AllocateLarge((floats + kBrickVoxels) * sizeof(float), /*zeroed=*/true);
    }
    zero_brick = static_cast<int32_t>((slots + kMaxLanes) * kBrickVoxels * vpv);
    keys = cache.keys.data();
    parts = cache.parts.data();
    bricks = reinterpret_cast<float*>(cache.values.get());
    mask = slots - 1;
    ert_enabled = sc.request().ert < 1.0;
    {
      // The entries i < clear_entries interpolate to α = 0 exactly (lo.a = d.a = 0).
      const BakedTransferFunction::View t = sc.table().view();
      while (clear_entries < t.entries && t.steps[clear_entries].lo.a == 0.0f &&
             t.steps[clear_entries].d.a == 0.0f)
        ++clear_entries;
    }
    if (sc.request().track_visible_cells)
      visible.assign(static_cast<size_t>(bc[0] * bc[1] * bc[2]), 0);
    shading = sc.request().tf.shading();
    if (ZC_RENDER_PACKETS && vpv == 1 && !shading.enabled && visible.empty() && narrow)
      packet_lanes = std::min(g_max_packet_lanes.load(std::memory_order_relaxed), CpuPacketLanes());
    if (packet_lanes < 4) packet_lanes = 1;
  }

  const Camera& camera() const { return scene.camera(); }

  // Voxel coordinates → clamped base voxel and fractions (docs/design.md §3).
  void VoxelCoords(const Vec3d& q, int64_t* base, float* frac) const {
    for (int a = 0; a < 3; ++a) kernels::SplitAxis(q[a], top[a], &base[a], &frac[a]);
  }

  // Per ray, voxel coordinates of sample k are q0 + k·dq (world_frame.h's VoxelRay: q =
  // A⁻¹(p − p₀) with p = o + k·Δ·ω, rearranged to avoid a matrix product per sample; equal to
  // docs/design.md §3 up to rounding). The ray's samples in the box, its cells and its skips all
  // come from these coordinates.
  struct RayCoords {
    double q0[3], dq[3];
    double inv_dq[3];  // 1 / dq: where the ray meets a plane, as a guess (RegionEnd)
    Ray AsVoxelRay() const { return {{q0[0], q0[1], q0[2]}, {dq[0], dq[1], dq[2]}}; }
  };
  RayCoords CoordsOf(const Ray& ray) const {
    const VoxelRay vr = ToVoxelRay(frame, ray, scene.delta());
    RayCoords rc;
    for (int a = 0; a < 3; ++a) {
      rc.q0[a] = vr.q0[a];
      rc.dq[a] = vr.dq[a];
      rc.inv_dq[a] = 1.0 / rc.dq[a];
    }
    return rc;
  }
  // The ray's samples whose voxel coordinates lie in the box [−½, n − ½]³.
  SampleRange VoxelRange(const RayCoords& rc) const {
    return SampleIndexRange(rc.AsVoxelRay(), vox_lo, vox_hi, 1.0);
  }
  __attribute__((always_inline)) void SampleCoords(const RayCoords& rc, int64_t k, int64_t* base,
                                                   float* frac) const {
#if ZC_RENDER_SSE2
    if (narrow) return kernels::Split3Sse2(rc.q0, rc.dq, top, k, base, frac);
#endif
    kernels::Split3Scalar(rc.q0, rc.dq, top, k, base, frac);
  }

  __attribute__((always_inline)) const float* Brick(int64_t cx, int64_t cy, int64_t cz) {
    const int64_t key = CellKey(cx, cy, cz);
    if (key == last_key) return last_brick;
    uint64_t h = static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull;
    const size_t slot = static_cast<size_t>(h >> 40) & mask;
    float* brick = bricks + slot * kBrickVoxels * vpv;
    if (keys[slot] != key) {
      ++counters.bricks_assembled;
      keys[slot] = -1;  // a cell fetch that throws must not leave a half-written brick named
      Assemble(cx, cy, cz, slot);
      keys[slot] = key;
    }
    last_key = key;
    last_brick = brick;
    last_slot = slot;
    return brick;
  }

  // Makes the parts `read` of the brick in `slot` (of cell cx, cy, cz) hold their values.
  __attribute__((always_inline)) void EnsureParts(size_t slot, int64_t cx, int64_t cy, int64_t cz,
                                                  unsigned read) {
    if (const unsigned missing = read & ~static_cast<unsigned>(parts[slot]))
      FillParts(slot, cx, cy, cz, missing);
  }
  __attribute__((noinline)) void FillParts(size_t slot, int64_t cx, int64_t cy, int64_t cz,
                                           unsigned missing) {
    for (; missing; missing &= missing - 1) {
      const int q = std::countr_zero(missing);
      AssemblePart(cx, cy, cz, bricks + slot * kBrickVoxels, q);
      parts[slot] = static_cast<uint8_t>(parts[slot] | (1u << q));
    }
  }

  // The scalar path's current cell and last brick looked up are no longer trusted.
  void ForgetCurrentBrick() {
    cur_cell_xyz[0] = cur_cell_xyz[1] = cur_cell_xyz[2] = -1;
    last_key = -1;
  }

  // Fills the brick in `slot` with voxels (4cx..4cx+4, ...) clamped to the volume, from ≤ 8
  // cells. A scalar brick clear of the far faces gets its own cell's part only: the others
  // come when a sample reads them (EnsureParts), so a cell whose rays stop before its last
  // voxel plane never decodes its neighbours for it (docs/render.md: 1.56x -> 1.39x cells per
  // visible cell for the opaque head view).
  __attribute__((noinline)) void Assemble(int64_t cx, int64_t cy, int64_t cz, size_t slot) {
    float* brick = bricks + slot * kBrickVoxels * vpv;
    if (vpv == 1 && 4 * cx + 4 <= n[0] - 1 && 4 * cy + 4 <= n[1] - 1 && 4 * cz + 4 <= n[2] - 1) {
      // The apron parts whose cells are at hand (no decode) come now: a brick whose every part
      // holds values needs no check per sample (a warm frame fills almost every brick here).
      // All eight cells are found before any is read, their lines asked for at once: a brick's
      // cells lie anywhere in the cell cache, and reading them one after the other waited for
      // each in turn.
      const float* values[8];
      unsigned held = 0;
      for (int q = 0; q < 8; ++q) {
        int64_t block;
        int cell;
        PartCell(cx, cy, cz, q, &block, &cell);
        values[q] = q == 0 ? thread->Cell(block, cell) : thread->CellIfAtHand(block, cell);
        if (!values[q]) continue;
        held |= 1u << q;
        // Parts with dz = 0 read all four z-slices of 16 voxels (a line each); the others one.
        const int lines = q < 4 ? 4 : 1;
        for (int i = 0; i < lines; ++i) __builtin_prefetch(values[q] + 16 * i);
      }
      for (unsigned h = held; h; h &= h - 1) {
        const int q = std::countr_zero(h);
        CopyPart(values[q], brick, q);
      }
      parts[slot] = static_cast<uint8_t>(held);
      return;
    }
    parts[slot] = kAllParts;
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
  // Part q = dx + 2·dy + 4·dz of a scalar brick clear of the volume's far faces (no clamping):
  // cell (cx + dx, cy + dy, cz + dz) gives whole rows of 4 (or the one voxel of the apron), the
  // same value · scale + offset per voxel.
  void AssemblePart(int64_t cx, int64_t cy, int64_t cz, float* brick, int q) {
    int64_t block;
    int cell;
    PartCell(cx, cy, cz, q, &block, &cell);
    CopyPart(thread->Cell(block, cell), brick, q);
  }
  // The block and cell that part q of cell (cx, cy, cz)'s brick comes from.
  void PartCell(int64_t cx, int64_t cy, int64_t cz, int q, int64_t* block, int* cell) const {
    render::PartCell(n_blocks_x(), n_blocks_y(), cx, cy, cz, q, block, cell);
  }
  // Part q's voxels from its cell's values.
  void CopyPart(const float* values, float* brick, int q) const {
    const float scale = source.value_scale(), offset = source.value_offset();
    const int dx = q & 1, dy = q >> 1 & 1, dz = q >> 2 & 1;
    const int rows_y = dy ? 1 : 4, rows_z = dz ? 1 : 4;
#if ZC_RENDER_SSE2
    const __m128 scale_v = _mm_set1_ps(scale), offset_v = _mm_set1_ps(offset);
#endif
    for (int lz = 0; lz < rows_z; ++lz)
      for (int ly = 0; ly < rows_y; ++ly) {
        const float* in = values + 4 * ly + 16 * lz;
        float* out = brick + 4 * dx + kBrickEdge * (4 * dy + ly + kBrickEdge * (4 * dz + lz));
        if (dx) {
          out[0] = in[0] * scale + offset;
          continue;
        }
#if ZC_RENDER_SSE2
        _mm_storeu_ps(out, _mm_add_ps(_mm_mul_ps(_mm_loadu_ps(in), scale_v), offset_v));
#else
        for (int lx = 0; lx < 4; ++lx) out[lx] = in[lx] * scale + offset;
#endif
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
    EnsureParts(last_slot, base[0] >> 2, base[1] >> 2, base[2] >> 2,
                PartsRead(base[0], base[1], base[2]));
    const float* p = b + (lx + kBrickEdge * (ly + kBrickEdge * lz)) * vpv + ch;
    return vpv == 1 ? kernels::TrilinearStrided<1>(p, f) : kernels::TrilinearStrided<4>(p, f);
  }

  float ValueAt(const Vec3d& q) {
    int64_t base[3];
    float f[3];
    VoxelCoords(q, base, f);
    return Interpolate(base, f, vpv - 1);
  }

  // Largest k' ≥ k (≤ last) whose base voxel stays in [lo, hi) on every axis, given that k's
  // does. Base voxels move monotonically along a ray, so the samples inside are k..k' and a
  // search on the very coordinates the sampler computes is exact. Where the ray's q0 + k·dq
  // meets the region's faces gives the answer to within a sample or two: the predicate checks
  // it and the step next to it (a gallop and bisection take over should it be further off).
  __attribute__((always_inline)) int64_t RegionEnd(const RayCoords& rc, int64_t k, int64_t last,
                                                   const int64_t* lo, const int64_t* hi) const {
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
      return kernels::TrilinearStrided<kVpv>(p + kVpv - 1, f);
    }
  }
  static constexpr int kMaxLanes = 16;  // the widest packet of rays (see RenderPacket)

  // Front-to-back sums C (r, g, b) and A of one ray.
  struct Accum {
#if ZC_RENDER_SSE2
    __m128 rgb = _mm_setzero_ps();  // lanes r, g, b (the fourth is unused)
#else
    float rgb[3] = {0, 0, 0};
#endif
    float a = 0;
  };

  // Composites one classified sample: w = (1 − A)·α′, C += w·rgb, A += w (docs/design.md §3). With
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

  // Cell (cx, cy, cz)'s key in the cell grid: the brick cache's and Visibility::InvisibleShift's.
  int64_t CellKey(int64_t cx, int64_t cy, int64_t cz) const {
    return cx + cell_grid[0] * (cy + cell_grid[1] * cz);
  }

  // The last sample index ≥ k of the invisible region of edge 2^shift holding sample k's base.
  __attribute__((always_inline)) int64_t SkipEnd(const RayCoords& rc, int64_t k, int64_t last,
                                                 const int64_t* base, int shift) const {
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

  // One ray, docs/design.md §3: samples k in the box, front to back. `cur_*` is the cell of the
  // last sample taken and its brick; a sample in another cell first asks the visibility masks and
  // skips the invisible region it entered (exactly: RegionEnd uses the sampler's coordinates).
  template <int kVpv>
  void RenderRay(int x, int y, float* out) {
    const Ray ray = camera().PixelRay(x, y);
    const RayCoords rc = CoordsOf(ray);
    const SampleRange range = VoxelRange(rc);
    const BakedTransferFunction::View table = scene.table().view();
    const float ert = ert_enabled ? static_cast<float>(scene.request().ert) : INFINITY;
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
        if (const int shift = scene.InvisibleShift(CellKey(cx, cy, cz))) {
          const int64_t end = SkipEnd(rc, k, range.last, base, shift);
          skipped += static_cast<uint64_t>(end - k + 1);
          k = end;
          continue;
        }
        cur_cell_xyz[0] = cx;
        cur_cell_xyz[1] = cy;
        cur_cell_xyz[2] = cz;
        cur_brick = Brick(cx, cy, cz);
        cur_slot = last_slot;
      }
      ++samples;
      EnsureParts(cur_slot, cx, cy, cz, PartsRead(base[0], base[1], base[2]));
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
        if (!visible.empty())
          visible[(cx >> 2) + bc[0] * ((cy >> 2) + bc[1] * (cz >> 2))] |=
              1ull << codec::CellIndex(static_cast<int>(cx & 3), static_cast<int>(cy & 3),
                                       static_cast<int>(cz & 3));
        float rgb[4];
#if ZC_RENDER_SSE2
        _mm_storeu_ps(rgb, c);
#else
        for (int i = 0; i < 4; ++i) rgb[i] = c[i];
#endif
        if constexpr (kVpv == 4)
          for (int ch = 0; ch < 3; ++ch)
            rgb[ch] = kernels::TrilinearStrided<4>(p + ch, f) * (1.0f / 255.0f);
        if (shading.enabled) {
          const double kd = static_cast<double>(k);
          Shade({rc.q0[0] + kd * rc.dq[0], rc.q0[1] + kd * rc.dq[1], rc.q0[2] + kd * rc.dq[2]},
                ray.dir, &rgb[0], &rgb[1], &rgb[2]);
          cur_brick = Brick(cx, cy, cz);  // the gradient's bricks may have evicted it
          cur_slot = last_slot;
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
  // Packets of rays in SIMD lanes, for the plain path (one value per voxel, no shading, no
  // visible-cell tracking, narrow dimensions): four in SSE4.1 vectors, eight in AVX2 ones where
  // the CPU has them. Every lane performs exactly RenderRay's operations on its own ray, in the
  // same order — only several rays share an instruction — so each pixel has the one-ray path's
  // bits. The lanes step through k together; a lane takes sample k when k is in its range and
  // not inside a region it skips; a lane that enters another cell asks the visibility masks
  // alone (Visibility::InvisibleShift and SkipEnd, as RenderRay does).
  // A packet's pixels: lane l is pixel (x0 + l % pw, y0 + l / pw) if that lies within w × h,
  // written at out + (l / pw)·row_stride + (l % pw)·channels.
  struct PacketRect {
    int x0, y0, w, h, pw;
    float* out;
    size_t row_stride;
    int channels;
    bool Has(int l) const { return l % pw < w && l / pw < h; }
    int X(int l) const { return x0 + l % pw; }
    int Y(int l) const { return y0 + l / pw; }
    float* Out(int l) const {
      return out + static_cast<size_t>(l / pw) * row_stride +
             static_cast<size_t>(l % pw) * channels;
    }
  };

  // The scalar side of a packet of L rays: their coordinates, ranges and skips, bricks, and
  // which lanes take sample k. Sample indices are kept relative to k0 (the packet's first) in
  // 32 bits, so the kernels find the lanes taking sample k with two vector compares: lane l
  // takes it when next[l] ≤ k ≤ last[l]. A skip moves next[l] past the region; ERT sets last[l]
  // to −1.
  template <int L>
  struct Lanes {
    RayCoords rc[L];
    alignas(64) double q0[3][L], dq[3][L];  // rc by axis, for vector loads
    alignas(64) int32_t next[L], last[L];   // a lane takes samples k0 + next..k0 + last
    // The lane's current brick as an offset in bricks (the zero brick before its first cell).
    // Idle lanes read it too, weight 0: no choice per step of what to read. (Its values are
    // finite, and a NaN or infinity would still give a finite table entry: Position maps
    // them into [0, entries].)
    alignas(64) int32_t brick[L];
    // The parts of the lane's brick holding values, in the low byte; the upper bytes are ones
    // (they cancel the byte shuffle's upper bytes in the check of RenderPacket).
    alignas(64) int32_t parts[L];
    unsigned act = 0;    // lanes taking sample k
    unsigned whole = 0;  // lanes whose brick holds every part: nothing to check
    int64_t k0 = 0;
    int32_t k = 0;  // relative to k0
    uint64_t samples = 0, skipped = 0;
    // Lazy skips (RenderPacketAvx512): lanes `lazy` skip while their base voxel stays in the
    // invisible region [skip_lo, skip_hi) they entered, which the step's own coordinates tell,
    // instead of searching for its end (RegionEnd) at once. The search runs only when no lane
    // takes a sample (the packet then jumps ahead). The same samples, skips and counts.
    alignas(64) int32_t skip_lo[3][L], skip_hi[3][L];
    unsigned lazy = 0;
    alignas(64) double idq[3][L];  // rc's inv_dq by axis, for EndLazySkips16
    int64_t Absolute(int32_t rel) const { return k0 + rel; }
  };

  // The lanes' rays and ranges. False when a lane's range does not fit the 32-bit relative
  // indices (a sample count of 2^31 on one ray): the caller then traces the rays one by one.
  template <int L>
  bool StartLanes(Lanes<L>* p, const PacketRect& r) {
    SampleRange range[L];
    // An unused lane gets lane 0's ray (a packet's first pixel is always in the tile): finite
    // coordinates, never taken.
    Ray rays[L];
    unsigned has = 0;
    for (int l = 0; l < L; ++l) {
      if (r.Has(l)) has |= 1u << l;
      rays[l] = camera().PixelRay(r.X(has >> l & 1 ? l : 0), r.Y(has >> l & 1 ? l : 0));
    }
    Ray voxel_rays[L];
    for (int l = 0; l < L; ++l) {
      p->rc[l] = CoordsOf(rays[l]);
      voxel_rays[l] = p->rc[l].AsVoxelRay();
    }
#if ZC_RENDER_AVX2
    if constexpr (L == 16)
      SampleIndexRanges16(voxel_rays, has, range);
    else
#endif
      for (int l = 0; l < L; ++l) range[l] = has >> l & 1 ? VoxelRange(p->rc[l]) : SampleRange{};
    int64_t k0 = INT64_MAX;
    for (int l = 0; l < L; ++l) {
      if (range[l].first <= range[l].last) k0 = std::min(k0, range[l].first);
      for (int a = 0; a < 3; ++a) {
        if constexpr (L == 16) p->idq[a][l] = p->rc[l].inv_dq[a];  // EndLazySkips16's only
        p->q0[a][l] = p->rc[l].q0[a];
        p->dq[a][l] = p->rc[l].dq[a];
      }
      p->brick[l] = zero_brick;
      p->parts[l] = LaneParts(kAllParts);
    }
    if (k0 == INT64_MAX) k0 = 0;
    p->k0 = k0;
    const int64_t span = g_packet_index_span.load(std::memory_order_relaxed);
    for (int l = 0; l < L; ++l) {
      p->next[l] = 0;
      p->last[l] = -1;
      if (range[l].first > range[l].last) continue;
      if (range[l].last - k0 >= span) return false;
      p->next[l] = static_cast<int32_t>(range[l].first - k0);
      p->last[l] = static_cast<int32_t>(range[l].last - k0);
    }
    p->k = 0;
    p->whole = (1u << L) - 1;
    for (size_t& slot : lane_slot) slot = SIZE_MAX;
    return true;
  }

  // No lane takes sample k: on to the first sample a lane takes. False once every lane is done.
  template <int L>
  static bool ResumeLanes(Lanes<L>* p) {
    int32_t resume = INT32_MAX;
    for (int l = 0; l < L; ++l)
      if (p->next[l] > p->k && p->next[l] <= p->last[l]) resume = std::min(resume, p->next[l]);
    p->k = resume;
    return resume != INT32_MAX;
  }

  // Lanes `changed` took sample k in another cell than their current one (base: voxel
  // coordinates by axis). An invisible cell starts a skip; a visible one becomes current.
  // Returns the lanes whose new cell is visible.
  template <int L, bool kLazy = false>
  __attribute__((always_inline)) unsigned EnterCells(Lanes<L>* p, unsigned changed,
                                                     const int32_t (*base)[L]) {
    unsigned entered = 0;
    for (; changed; changed &= changed - 1) {
      const int l = std::countr_zero(changed);
      const int64_t cx = base[0][l] >> 2, cy = base[1][l] >> 2, cz = base[2][l] >> 2;
      const int64_t key = CellKey(cx, cy, cz);
      if (const int shift = scene.InvisibleShift(key)) {
        if constexpr (kLazy) {
          for (int a = 0; a < 3; ++a) {
            p->skip_lo[a][l] = (base[a][l] >> shift) << shift;
            p->skip_hi[a][l] = p->skip_lo[a][l] + (1 << shift);
          }
          p->lazy |= 1u << l;
          p->act &= ~(1u << l);
          continue;
        }
        const int64_t b64[3] = {base[0][l], base[1][l], base[2][l]};
        const int64_t k = p->Absolute(p->k);
        const int64_t end = SkipEnd(p->rc[l], k, p->Absolute(p->last[l]), b64, shift);
        p->skipped += static_cast<uint64_t>(end - k + 1);
        p->next[l] = static_cast<int32_t>(end + 1 - p->k0);  // ≤ last + 1
        p->act &= ~(1u << l);
        continue;
      }
      entered |= 1u << l;
      p->brick[l] = LaneBrick(l, key, cx, cy, cz);
      p->parts[l] = LaneParts(parts[lane_slot[l]]);
      if (parts[lane_slot[l]] == kAllParts)
        p->whole |= 1u << l;
      else
        p->whole &= ~(1u << l);
    }
    return entered;
  }

  // A lane's entry of Lanes::parts for a brick holding `parts`.
  static int32_t LaneParts(uint8_t parts) {
    return static_cast<int32_t>(0xFFFFFF00u | parts);
  }
  // Lanes `lanes` (base voxels `base`) read parts of their brick that miss values: fill them.
  template <int L>
  void FillLaneParts(Lanes<L>* p, unsigned lanes, const int32_t (*base)[L]) {
    for (; lanes; lanes &= lanes - 1) {
      const int l = std::countr_zero(lanes);
      const int32_t bx = base[0][l], by = base[1][l], bz = base[2][l];
      const size_t slot = lane_slot[l];
      EnsureParts(slot, bx >> 2, by >> 2, bz >> 2, PartsRead(bx, by, bz));
      p->parts[l] = LaneParts(parts[slot]);
      if (parts[slot] == kAllParts) p->whole |= 1u << l;
    }
  }

  // The lanes of `stop` (A ≥ ert after sample k, taking it) stop there.
  template <int L>
  void StopLanes(Lanes<L>* p, unsigned stop) {
    counters.rays_terminated += static_cast<uint64_t>(std::popcount(stop));
    for (; stop; stop &= stop - 1) p->last[std::countr_zero(stop)] = -1;
  }

  // A packet's rays one by one (RenderPixel), where its sample indices do not fit Lanes.
  void RenderRaysOfPacket(const PacketRect& r) {
    ++counters.packets_traced_as_rays;
    float px[4];
    for (int l = 0; l < kMaxLanes; ++l) {
      if (!r.Has(l)) continue;
      RenderPixel(r.X(l), r.Y(l), px);
      for (int c = 0; c < r.channels; ++c) r.Out(l)[c] = px[c];
    }
  }

  template <int L>
  void FinishLanes(const Lanes<L>& p, const float (*sums)[L], const PacketRect& r) {
    counters.samples += p.samples;
    counters.samples_skipped += p.skipped;
    ForgetCurrentBrick();  // the one-ray path's: the lanes' bricks may have replaced it
    for (int l = 0; l < L; ++l)
      if (r.Has(l)) Finish(sums[0][l], sums[1][l], sums[2][l], sums[3][l], r.Out(l));
  }

  // The brick of cell (cx, cy, cz) for lane l, never evicting a brick another lane reads: on a
  // miss whose slot another lane holds, the lane's private slot (after the cache's) takes it.
  // Returns the brick's offset in `bricks`.
  int32_t LaneBrick(int l, int64_t key, int64_t cx, int64_t cy, int64_t cz) {
    const uint64_t h = static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull;
    size_t slot = static_cast<size_t>(h >> 40) & mask;
    if (keys[slot] != key) {
      for (int j = 0; j < kMaxLanes; ++j)
        if (j != l && lane_slot[j] == slot) slot = mask + 1 + static_cast<size_t>(l);
      ++counters.bricks_assembled;
      keys[slot] = -1;
      Assemble(cx, cy, cz, slot);
      keys[slot] = key;
    }
    lane_slot[l] = slot;
    return static_cast<int32_t>(slot * kBrickVoxels);
  }

  // Four lanes' (p0, p1, psy, psy1) and (psz, psz1, pszy, pszy1) at base + at[i], transposed:
  // v1[c] and v2[c] hold corner c of the four lanes.
  static void LoadCorners(const float* base, const int32_t* at, __m128* v1, __m128* v2) {
    constexpr int sy = kBrickEdge, sz = kBrickEdge * kBrickEdge;
    for (int i = 0; i < 4; ++i) {
      const float* q = base + at[i];
      v1[i] = _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(q)),
                           reinterpret_cast<const __m64*>(q + sy));
      v2[i] = _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(q + sz)),
                           reinterpret_cast<const __m64*>(q + sz + sy));
    }
    _MM_TRANSPOSE4_PS(v1[0], v1[1], v1[2], v1[3]);
    _MM_TRANSPOSE4_PS(v2[0], v2[1], v2[2], v2[3]);
  }

  // Four lanes' interpolated table entries (the Lookup of their positions), transposed into
  // r, g, b, α across the lanes. One record per lane: entry and difference to the next (~3%
  // faster frames than two entries and a subtraction).
  static void LoadEntries(const RgbaStep* steps, const int32_t* idx, const float* f, __m128* c) {
    for (int i = 0; i < 4; ++i) {
      const RgbaStep& e = steps[idx[i]];
      c[i] = _mm_add_ps(_mm_loadu_ps(&e.lo.r), _mm_mul_ps(_mm_loadu_ps(&e.d.r), _mm_set1_ps(f[i])));
    }
    _MM_TRANSPOSE4_PS(c[0], c[1], c[2], c[3]);
  }

  void RenderPacket(const PacketRect& r) {
    constexpr int L = 4;
    Lanes<L> p;
    if (!StartLanes(&p, r)) return RenderRaysOfPacket(r);
    const BakedTransferFunction::View table = scene.table().view();
    const __m128d zero_d = _mm_setzero_pd();
    __m128d top_d[3];
    __m128i cur_v[3];  // per axis, the lanes' current cells (-1: none)
    for (int a = 0; a < 3; ++a) {
      top_d[a] = _mm_set1_pd(top[a]);
      cur_v[a] = _mm_set1_epi32(-1);
    }
    __m128 acc_r = _mm_setzero_ps(), acc_g = acc_r, acc_b = acc_r, acc_a = acc_r;
    const __m128 one = _mm_set1_ps(1.0f),
                 ert_v =
                     _mm_set1_ps(ert_enabled ? static_cast<float>(scene.request().ert) : INFINITY);
    const __m128 vmin_v = _mm_set1_ps(table.vmin_f), inv_v = _mm_set1_ps(table.inv_width);
    const __m128 entries_f_v = _mm_set1_ps(table.entries_f);
    const __m128i entries_max = _mm_set1_epi32(table.entries - 1);
    const __m128i lane_bits = _mm_set_epi32(8, 4, 2, 1), three = _mm_set1_epi32(3);
    __m128i parts_v = _mm_load_si128(reinterpret_cast<const __m128i*>(p.parts));
    __m128i brick_v = _mm_set1_epi32(zero_brick);  // the lanes' bricks (offsets in bricks)
    __m128i next_v = _mm_load_si128(reinterpret_cast<const __m128i*>(p.next)),
            last_v = _mm_load_si128(reinterpret_cast<const __m128i*>(p.last));
    for (;;) {
      const __m128i k_v = _mm_set1_epi32(p.k);  // lanes with next ≤ k ≤ last take sample k
      p.act = ~static_cast<unsigned>(_mm_movemask_ps(_mm_castsi128_ps(
                  _mm_or_si128(_mm_cmpgt_epi32(k_v, last_v), _mm_cmpgt_epi32(next_v, k_v))))) &
              0xFu;
      if (!p.act) {
        if (!ResumeLanes(&p)) break;
        continue;
      }
      // Coordinates of sample k: Split3Sse2's operations on lane pairs.
      const __m128d kd = _mm_set1_pd(static_cast<double>(p.Absolute(p.k)));
      __m128i base_v[3], cell_v[3];
      __m128 frac_v[3];
      for (int a = 0; a < 3; ++a) {
        __m128d lo = _mm_add_pd(_mm_load_pd(p.q0[a]), _mm_mul_pd(kd, _mm_load_pd(p.dq[a])));
        __m128d hi = _mm_add_pd(_mm_load_pd(p.q0[a] + 2), _mm_mul_pd(kd, _mm_load_pd(p.dq[a] + 2)));
        lo = _mm_min_pd(top_d[a], _mm_max_pd(zero_d, lo));
        hi = _mm_min_pd(top_d[a], _mm_max_pd(zero_d, hi));
        const __m128i ilo = _mm_cvttpd_epi32(lo), ihi = _mm_cvttpd_epi32(hi);
        base_v[a] = _mm_unpacklo_epi64(ilo, ihi);
        cell_v[a] = _mm_srai_epi32(base_v[a], 2);
        frac_v[a] = _mm_movelh_ps(_mm_cvtpd_ps(_mm_sub_pd(lo, _mm_cvtepi32_pd(ilo))),
                                  _mm_cvtpd_ps(_mm_sub_pd(hi, _mm_cvtepi32_pd(ihi))));
      }
      __m128i same = _mm_set1_epi32(-1);
      for (int a = 0; a < 3; ++a) same = _mm_and_si128(same, _mm_cmpeq_epi32(cell_v[a], cur_v[a]));
      if (const unsigned changed =
              ~static_cast<unsigned>(_mm_movemask_ps(_mm_castsi128_ps(same))) & p.act) {
        alignas(16) int32_t base[3][L];
        for (int a = 0; a < 3; ++a) _mm_store_si128(reinterpret_cast<__m128i*>(base[a]), base_v[a]);
        const unsigned entered = EnterCells(&p, changed, base);
        // Their cells become current, in registers (no stores into a vector read next step).
        const __m128i m = _mm_cmpeq_epi32(
            _mm_and_si128(_mm_set1_epi32(static_cast<int>(entered)), lane_bits), lane_bits);
        for (int a = 0; a < 3; ++a) cur_v[a] = _mm_blendv_epi8(cur_v[a], cell_v[a], m);
        parts_v = _mm_blendv_epi8(
            parts_v, _mm_setr_epi32(p.parts[0], p.parts[1], p.parts[2], p.parts[3]), m);
        brick_v = _mm_blendv_epi8(
            brick_v, _mm_setr_epi32(p.brick[0], p.brick[1], p.brick[2], p.brick[3]), m);
        if (changed & ~entered)  // skips moved their next
          next_v = _mm_setr_epi32(p.next[0], p.next[1], p.next[2], p.next[3]);
        if (!p.act) continue;
      }
      const __m128i taking_i = _mm_cmpeq_epi32(
          _mm_and_si128(_mm_set1_epi32(static_cast<int>(p.act)), lane_bits), lane_bits);
      p.samples += static_cast<uint64_t>(std::popcount(p.act));
      // Brick offsets (bx & 3) + 5·((by & 3) + 5·(bz & 3)); idle lanes read the zero brick.
      const __m128i ox = _mm_and_si128(base_v[0], three), oy = _mm_and_si128(base_v[1], three),
                    oz = _mm_and_si128(base_v[2], three);
      // Lanes with a brick that misses parts: the parts each reads (kPartsRead of its pattern,
      // by a byte shuffle) against those it holds.
      if (p.act & ~p.whole) {
        const __m128i parts_read = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(kPartsRead));
        const __m128i pattern = _mm_or_si128(
            _mm_srli_epi32(_mm_cmpeq_epi32(ox, three), 31),
            _mm_or_si128(_mm_slli_epi32(_mm_srli_epi32(_mm_cmpeq_epi32(oy, three), 31), 1),
                         _mm_slli_epi32(_mm_srli_epi32(_mm_cmpeq_epi32(oz, three), 31), 2)));
        const __m128i missing = _mm_and_si128(
            _mm_andnot_si128(parts_v, _mm_shuffle_epi8(parts_read, pattern)), taking_i);
        if (!_mm_testz_si128(missing, missing)) {
          alignas(16) int32_t b[3][L];
          for (int a = 0; a < 3; ++a) _mm_store_si128(reinterpret_cast<__m128i*>(b[a]), base_v[a]);
          FillLaneParts(&p,
                        static_cast<unsigned>(_mm_movemask_ps(
                            _mm_castsi128_ps(_mm_cmpgt_epi32(missing, _mm_setzero_si128())))),
                        b);
          parts_v = _mm_setr_epi32(p.parts[0], p.parts[1], p.parts[2], p.parts[3]);
        }
      }
      const __m128i yz = _mm_add_epi32(oy, _mm_add_epi32(_mm_slli_epi32(oz, 2), oz));
      const __m128i off = _mm_add_epi32(ox, _mm_add_epi32(_mm_slli_epi32(yz, 2), yz));
      // Where each lane reads. An idle lane reads its last brick (the zero brick before its first
      // cell): finite values with weight 0, and no wait for this step's lanes (see Lanes::brick).
      alignas(16) int32_t at[L];
      _mm_store_si128(reinterpret_cast<__m128i*>(at), _mm_add_epi32(brick_v, off));
      __m128 v1[4], v2[4];
      LoadCorners(bricks, at, v1, v2);
      const __m128 fx = frac_v[0], fy = frac_v[1], fz = frac_v[2];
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
      // Every lane taking the sample at an entry below clear_entries: α = 0 exactly, so the
      // composite would leave every sum as it is.
      if (!(static_cast<unsigned>(_mm_movemask_ps(
                _mm_castsi128_ps(_mm_cmpgt_epi32(idx, _mm_set1_epi32(clear_entries - 1))))) &
            p.act)) {
        ++p.k;
        continue;
      }
      alignas(16) int32_t idxs[L];
      alignas(16) float tfs[L];
      _mm_store_si128(reinterpret_cast<__m128i*>(idxs), idx);
      _mm_store_ps(tfs, _mm_sub_ps(pos, _mm_cvtepi32_ps(idx)));
      __m128 c[4];
      LoadEntries(table.steps, idxs, tfs, c);
      // Composite (w = 0 on idle lanes leaves their sums as they are).
      const __m128 taking = _mm_castsi128_ps(taking_i);
      const __m128 w = _mm_and_ps(_mm_mul_ps(_mm_sub_ps(one, acc_a), c[3]), taking);
      acc_r = _mm_add_ps(acc_r, _mm_mul_ps(w, c[0]));
      acc_g = _mm_add_ps(acc_g, _mm_mul_ps(w, c[1]));
      acc_b = _mm_add_ps(acc_b, _mm_mul_ps(w, c[2]));
      acc_a = _mm_add_ps(acc_a, w);
      if (const unsigned stop =
              static_cast<unsigned>(_mm_movemask_ps(_mm_cmpge_ps(acc_a, ert_v))) & p.act) {
        StopLanes(&p, stop);
        last_v = _mm_setr_epi32(p.last[0], p.last[1], p.last[2], p.last[3]);
      }
      ++p.k;
    }
    alignas(16) float sums[4][L];
    _mm_store_ps(sums[0], acc_r);
    _mm_store_ps(sums[1], acc_g);
    _mm_store_ps(sums[2], acc_b);
    _mm_store_ps(sums[3], acc_a);
    FinishLanes(p, sums, r);
  }

#if ZC_RENDER_AVX2
  // Transposes four vectors whose halves each hold one lane's 4 values: lane l in the low
  // halves, lane l + 4 in the high ones → value c of lanes 0..3 and 4..7 in v[c].
  __attribute__((target("avx2"), always_inline)) static void Transpose4x2(__m256* v) {
    const __m256 t0 = _mm256_unpacklo_ps(v[0], v[1]), t1 = _mm256_unpacklo_ps(v[2], v[3]);
    const __m256 t2 = _mm256_unpackhi_ps(v[0], v[1]), t3 = _mm256_unpackhi_ps(v[2], v[3]);
    v[0] = _mm256_shuffle_ps(t0, t1, _MM_SHUFFLE(1, 0, 1, 0));
    v[1] = _mm256_shuffle_ps(t0, t1, _MM_SHUFFLE(3, 2, 3, 2));
    v[2] = _mm256_shuffle_ps(t2, t3, _MM_SHUFFLE(1, 0, 1, 0));
    v[3] = _mm256_shuffle_ps(t2, t3, _MM_SHUFFLE(3, 2, 3, 2));
  }
  // LoadCorners for eight lanes: lanes l and l + 4 share a vector until the transposes.
  __attribute__((target("avx2"), always_inline)) static void LoadCorners8(const float* base,
                                                                          const int32_t* at,
                                                                          __m256* v1, __m256* v2) {
    constexpr int sy = kBrickEdge, sz = kBrickEdge * kBrickEdge;
    auto pair = [](const float* q) {  // (q[0], q[1], q[sy], q[sy + 1])
      return _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(q)),
                          reinterpret_cast<const __m64*>(q + sy));
    };
    for (int i = 0; i < 4; ++i) {
      const float *a = base + at[i], *b = base + at[i + 4];
      v1[i] = _mm256_insertf128_ps(_mm256_castps128_ps256(pair(a)), pair(b), 1);
      v2[i] = _mm256_insertf128_ps(_mm256_castps128_ps256(pair(a + sz)), pair(b + sz), 1);
    }
    Transpose4x2(v1);
    Transpose4x2(v2);
  }
  // LoadEntries for eight lanes (positions pos, entries idx): r, g, b, α across the lanes.
  __attribute__((target("avx2"), always_inline)) static void LoadEntries8(const RgbaStep* steps,
                                                                          const int32_t* idx,
                                                                          __m256 f, __m256* c) {
    for (int i = 0; i < 4; ++i) {
      const RgbaStep &a = steps[idx[i]], &b = steps[idx[i + 4]];
      const __m256 lo = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(&a.lo.r)),
                                             _mm_loadu_ps(&b.lo.r), 1);
      const __m256 d = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(&a.d.r)),
                                            _mm_loadu_ps(&b.d.r), 1);
      const __m256 fi =
          _mm256_permutevar8x32_ps(f, _mm256_setr_epi32(i, i, i, i, i + 4, i + 4, i + 4, i + 4));
      c[i] = _mm256_add_ps(lo, _mm256_mul_ps(d, fi));
    }
    Transpose4x2(c);
  }

  // RenderPacket on eight lanes: the same operations in 256-bit vectors (no FMA: each multiply
  // and add rounds as the scalar definition does).
  __attribute__((target("avx2"))) void RenderPacketAvx2(const PacketRect& r) {
    constexpr int L = 8;
    Lanes<L> p;
    if (!StartLanes(&p, r)) return RenderRaysOfPacket(r);
    const BakedTransferFunction::View table = scene.table().view();
    const __m256d zero_d = _mm256_setzero_pd();
    __m256d top_d[3];
    __m256i cur_v[3];
    for (int a = 0; a < 3; ++a) {
      top_d[a] = _mm256_set1_pd(top[a]);
      cur_v[a] = _mm256_set1_epi32(-1);
    }
    __m256 acc_r = _mm256_setzero_ps(), acc_g = acc_r, acc_b = acc_r, acc_a = acc_r;
    const __m256 one = _mm256_set1_ps(1.0f),
                 ert_v = _mm256_set1_ps(ert_enabled ? static_cast<float>(scene.request().ert)
                                                    : INFINITY);
    const __m256 vmin_v = _mm256_set1_ps(table.vmin_f), inv_v = _mm256_set1_ps(table.inv_width);
    const __m256 entries_f_v = _mm256_set1_ps(table.entries_f);
    const __m256i entries_max = _mm256_set1_epi32(table.entries - 1);
    const __m256i lane_bits = _mm256_set_epi32(128, 64, 32, 16, 8, 4, 2, 1),
                  three = _mm256_set1_epi32(3);
    __m256i parts_v = _mm256_load_si256(reinterpret_cast<const __m256i*>(p.parts));
    __m256i brick_v = _mm256_set1_epi32(zero_brick);
    __m256i next_v = _mm256_load_si256(reinterpret_cast<const __m256i*>(p.next)),
            last_v = _mm256_load_si256(reinterpret_cast<const __m256i*>(p.last));
    for (;;) {
      const __m256i k_v = _mm256_set1_epi32(p.k);
      p.act = ~static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(_mm256_or_si256(
                  _mm256_cmpgt_epi32(k_v, last_v), _mm256_cmpgt_epi32(next_v, k_v))))) &
              0xFFu;
      if (!p.act) {
        if (!ResumeLanes(&p)) break;
        continue;
      }
      const __m256d kd = _mm256_set1_pd(static_cast<double>(p.Absolute(p.k)));
      __m256i base_v[3], cell_v[3];
      __m256 frac_v[3];
      for (int a = 0; a < 3; ++a) {
        __m256d lo =
            _mm256_add_pd(_mm256_load_pd(p.q0[a]), _mm256_mul_pd(kd, _mm256_load_pd(p.dq[a])));
        __m256d hi = _mm256_add_pd(_mm256_load_pd(p.q0[a] + 4),
                                   _mm256_mul_pd(kd, _mm256_load_pd(p.dq[a] + 4)));
        lo = _mm256_min_pd(top_d[a], _mm256_max_pd(zero_d, lo));
        hi = _mm256_min_pd(top_d[a], _mm256_max_pd(zero_d, hi));
        const __m128i ilo = _mm256_cvttpd_epi32(lo), ihi = _mm256_cvttpd_epi32(hi);
        base_v[a] = _mm256_set_m128i(ihi, ilo);
        cell_v[a] = _mm256_srai_epi32(base_v[a], 2);
        frac_v[a] = _mm256_set_m128(_mm256_cvtpd_ps(_mm256_sub_pd(hi, _mm256_cvtepi32_pd(ihi))),
                                    _mm256_cvtpd_ps(_mm256_sub_pd(lo, _mm256_cvtepi32_pd(ilo))));
      }
      __m256i same = _mm256_set1_epi32(-1);
      for (int a = 0; a < 3; ++a)
        same = _mm256_and_si256(same, _mm256_cmpeq_epi32(cell_v[a], cur_v[a]));
      if (const unsigned changed =
              ~static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(same))) & p.act) {
        alignas(32) int32_t base[3][L];
        for (int a = 0; a < 3; ++a)
          _mm256_store_si256(reinterpret_cast<__m256i*>(base[a]), base_v[a]);
        const unsigned entered = EnterCells(&p, changed, base);
        const __m256i m = _mm256_cmpeq_epi32(
            _mm256_and_si256(_mm256_set1_epi32(static_cast<int>(entered)), lane_bits), lane_bits);
        for (int a = 0; a < 3; ++a) cur_v[a] = _mm256_blendv_epi8(cur_v[a], cell_v[a], m);
        parts_v =
            _mm256_blendv_epi8(parts_v,
                               _mm256_setr_epi32(p.parts[0], p.parts[1], p.parts[2], p.parts[3],
                                                 p.parts[4], p.parts[5], p.parts[6], p.parts[7]),
                               m);
        brick_v =
            _mm256_blendv_epi8(brick_v,
                               _mm256_setr_epi32(p.brick[0], p.brick[1], p.brick[2], p.brick[3],
                                                 p.brick[4], p.brick[5], p.brick[6], p.brick[7]),
                               m);
        if (changed & ~entered)
          next_v = _mm256_setr_epi32(p.next[0], p.next[1], p.next[2], p.next[3], p.next[4],
                                     p.next[5], p.next[6], p.next[7]);
        if (!p.act) continue;
      }
      const __m256i taking_i = _mm256_cmpeq_epi32(
          _mm256_and_si256(_mm256_set1_epi32(static_cast<int>(p.act)), lane_bits), lane_bits);
      p.samples += static_cast<uint64_t>(std::popcount(p.act));
      const __m256i ox = _mm256_and_si256(base_v[0], three),
                    oy = _mm256_and_si256(base_v[1], three),
                    oz = _mm256_and_si256(base_v[2], three);
      if (p.act & ~p.whole) {
        const __m256i parts_read = _mm256_broadcastsi128_si256(
            _mm_loadl_epi64(reinterpret_cast<const __m128i*>(kPartsRead)));
        const __m256i pattern = _mm256_or_si256(
            _mm256_srli_epi32(_mm256_cmpeq_epi32(ox, three), 31),
            _mm256_or_si256(
                _mm256_slli_epi32(_mm256_srli_epi32(_mm256_cmpeq_epi32(oy, three), 31), 1),
                _mm256_slli_epi32(_mm256_srli_epi32(_mm256_cmpeq_epi32(oz, three), 31), 2)));
        const __m256i missing = _mm256_and_si256(
            _mm256_andnot_si256(parts_v, _mm256_shuffle_epi8(parts_read, pattern)), taking_i);
        if (!_mm256_testz_si256(missing, missing)) {
          alignas(32) int32_t b[3][L];
          for (int a = 0; a < 3; ++a)
            _mm256_store_si256(reinterpret_cast<__m256i*>(b[a]), base_v[a]);
          FillLaneParts(&p,
                        static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(
                            _mm256_cmpgt_epi32(missing, _mm256_setzero_si256())))),
                        b);
          parts_v = _mm256_setr_epi32(p.parts[0], p.parts[1], p.parts[2], p.parts[3], p.parts[4],
                                      p.parts[5], p.parts[6], p.parts[7]);
        }
      }
      const __m256i yz = _mm256_add_epi32(oy, _mm256_add_epi32(_mm256_slli_epi32(oz, 2), oz));
      const __m256i off = _mm256_add_epi32(ox, _mm256_add_epi32(_mm256_slli_epi32(yz, 2), yz));
      alignas(32) int32_t at[L];
      _mm256_store_si256(reinterpret_cast<__m256i*>(at), _mm256_add_epi32(brick_v, off));
      __m256 c1v[4], c2v[4];  // corner vectors of all eight lanes
      LoadCorners8(bricks, at, c1v, c2v);
      const __m256 fx = frac_v[0], fy = frac_v[1], fz = frac_v[2];
      const __m256 c00 = _mm256_add_ps(c1v[0], _mm256_mul_ps(_mm256_sub_ps(c1v[1], c1v[0]), fx));
      const __m256 c10 = _mm256_add_ps(c1v[2], _mm256_mul_ps(_mm256_sub_ps(c1v[3], c1v[2]), fx));
      const __m256 c01 = _mm256_add_ps(c2v[0], _mm256_mul_ps(_mm256_sub_ps(c2v[1], c2v[0]), fx));
      const __m256 c11 = _mm256_add_ps(c2v[2], _mm256_mul_ps(_mm256_sub_ps(c2v[3], c2v[2]), fx));
      const __m256 c0 = _mm256_add_ps(c00, _mm256_mul_ps(_mm256_sub_ps(c10, c00), fy));
      const __m256 c1 = _mm256_add_ps(c01, _mm256_mul_ps(_mm256_sub_ps(c11, c01), fy));
      const __m256 value = _mm256_add_ps(c0, _mm256_mul_ps(_mm256_sub_ps(c1, c0), fz));
      __m256 pos = _mm256_mul_ps(_mm256_sub_ps(value, vmin_v), inv_v);
      pos = _mm256_and_ps(pos, _mm256_cmp_ps(pos, _mm256_setzero_ps(), _CMP_GE_OQ));
      pos = _mm256_min_ps(entries_f_v, pos);
      const __m256i idx = _mm256_min_epi32(_mm256_cvttps_epi32(pos), entries_max);
      if (!(static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(
                _mm256_cmpgt_epi32(idx, _mm256_set1_epi32(clear_entries - 1))))) &
            p.act)) {  // as RenderPacket: every taking lane's α is 0
        ++p.k;
        continue;
      }
      alignas(32) int32_t idxs[L];
      _mm256_store_si256(reinterpret_cast<__m256i*>(idxs), idx);
      __m256 rgba[4];
      LoadEntries8(table.steps, idxs, _mm256_sub_ps(pos, _mm256_cvtepi32_ps(idx)), rgba);
      const __m256 taking = _mm256_castsi256_ps(taking_i);
      const __m256 w = _mm256_and_ps(_mm256_mul_ps(_mm256_sub_ps(one, acc_a), rgba[3]), taking);
      acc_r = _mm256_add_ps(acc_r, _mm256_mul_ps(w, rgba[0]));
      acc_g = _mm256_add_ps(acc_g, _mm256_mul_ps(w, rgba[1]));
      acc_b = _mm256_add_ps(acc_b, _mm256_mul_ps(w, rgba[2]));
      acc_a = _mm256_add_ps(acc_a, w);
      if (const unsigned stop =
              static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(acc_a, ert_v, _CMP_GE_OQ))) &
              p.act) {
        StopLanes(&p, stop);
        last_v = _mm256_setr_epi32(p.last[0], p.last[1], p.last[2], p.last[3], p.last[4], p.last[5],
                                   p.last[6], p.last[7]);
      }
      ++p.k;
    }
    alignas(32) float sums[4][L];
    _mm256_store_ps(sums[0], acc_r);
    _mm256_store_ps(sums[1], acc_g);
    _mm256_store_ps(sums[2], acc_b);
    _mm256_store_ps(sums[3], acc_a);
    FinishLanes(p, sums, r);
  }

// GCC 12's AVX-512 headers start their results from _mm512_undefined_*(), which
// -Wmaybe-uninitialized and -Wuninitialized report at every intrinsic: a known false positive.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#define ZC_AVX512 __attribute__((target("avx512f,avx512dq,avx512bw,avx512vl")))
  // Transposes four vectors whose 128-bit parts each hold one lane's 4 values (lanes l, l + 4,
  // l + 8, l + 12 in parts 0..3 of v[l]) → value c of lanes 0..15 in v[c].
  ZC_AVX512 __attribute__((always_inline)) static void Transpose4x4(__m512* v) {
    const __m512 t0 = _mm512_unpacklo_ps(v[0], v[1]), t1 = _mm512_unpacklo_ps(v[2], v[3]);
    const __m512 t2 = _mm512_unpackhi_ps(v[0], v[1]), t3 = _mm512_unpackhi_ps(v[2], v[3]);
    v[0] = _mm512_shuffle_ps(t0, t1, _MM_SHUFFLE(1, 0, 1, 0));
    v[1] = _mm512_shuffle_ps(t0, t1, _MM_SHUFFLE(3, 2, 3, 2));
    v[2] = _mm512_shuffle_ps(t2, t3, _MM_SHUFFLE(1, 0, 1, 0));
    v[3] = _mm512_shuffle_ps(t2, t3, _MM_SHUFFLE(3, 2, 3, 2));
  }
  // Four 128-bit vectors as the parts of one 512-bit vector.
  ZC_AVX512 __attribute__((always_inline)) static __m512 Join4(__m128 a, __m128 b, __m128 c,
                                                               __m128 d) {
    const __m256 ab = _mm256_insertf128_ps(_mm256_castps128_ps256(a), b, 1);
    const __m256 cd = _mm256_insertf128_ps(_mm256_castps128_ps256(c), d, 1);
    return _mm512_insertf32x8(_mm512_castps256_ps512(ab), cd, 1);
  }
  // LoadCorners for sixteen lanes.
  ZC_AVX512 __attribute__((always_inline)) static void LoadCorners16(const float* base,
                                                                     const int32_t* at, __m512* v1,
                                                                     __m512* v2) {
    constexpr int sy = kBrickEdge, sz = kBrickEdge * kBrickEdge;
    auto pair = [](const float* q) {  // (q[0], q[1], q[sy], q[sy + 1])
      return _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(q)),
                          reinterpret_cast<const __m64*>(q + sy));
    };
    for (int i = 0; i < 4; ++i) {
      const float *a = base + at[i], *b = base + at[i + 4], *c = base + at[i + 8],
                  *d = base + at[i + 12];
      v1[i] = Join4(pair(a), pair(b), pair(c), pair(d));
      v2[i] = Join4(pair(a + sz), pair(b + sz), pair(c + sz), pair(d + sz));
    }
    Transpose4x4(v1);
    Transpose4x4(v2);
  }
  // LoadEntries for sixteen lanes.
  ZC_AVX512 __attribute__((always_inline)) static void LoadEntries16(const RgbaStep* steps,
                                                                     const int32_t* idx, __m512 f,
                                                                     __m512* c) {
    for (int i = 0; i < 4; ++i) {
      const RgbaStep &a = steps[idx[i]], &b = steps[idx[i + 4]], &e = steps[idx[i + 8]],
                     &g = steps[idx[i + 12]];
      const __m512 lo = Join4(_mm_loadu_ps(&a.lo.r), _mm_loadu_ps(&b.lo.r), _mm_loadu_ps(&e.lo.r),
                              _mm_loadu_ps(&g.lo.r));
      const __m512 d = Join4(_mm_loadu_ps(&a.d.r), _mm_loadu_ps(&b.d.r), _mm_loadu_ps(&e.d.r),
                             _mm_loadu_ps(&g.d.r));
      const __m512 fi = _mm512_permutexvar_ps(
          _mm512_setr_epi32(i, i, i, i, i + 4, i + 4, i + 4, i + 4, i + 8, i + 8, i + 8, i + 8,
                            i + 12, i + 12, i + 12, i + 12),
          f);
      c[i] = _mm512_add_ps(lo, _mm512_mul_ps(d, fi));
    }
    Transpose4x4(c);
  }

  // SampleIndexRange's pieces on eight rays: a sample's coordinate o + w·(k·Δ), the clamp of a
  // guess (ClampIndexGuess), and its predicates entered(k) (w > 0 ? c ≥ lo : c ≤ hi) and
  // exited(k) (w > 0 ? c > hi : c < lo), `up` holding the lanes with w > 0.
  ZC_AVX512 __attribute__((always_inline)) static __m512d Coord8(__m512d o, __m512d w,
                                                                 __m512d delta, __m512i k) {
    return _mm512_add_pd(o, _mm512_mul_pd(w, _mm512_mul_pd(_mm512_cvtepi64_pd(k), delta)));
  }
  ZC_AVX512 __attribute__((always_inline)) static __m512i ClampGuess8(__m512d g) {
    constexpr int64_t kMax = int64_t{1} << 52;  // SampleIndexRange's kMaxSampleIndex
    __m512i gi = _mm512_cvttpd_epi64(g);
    gi = _mm512_mask_mov_epi64(
        gi, _mm512_cmp_pd_mask(g, _mm512_set1_pd(static_cast<double>(kMax)), _CMP_GE_OQ),
        _mm512_set1_epi64(kMax));
    return _mm512_mask_mov_epi64(gi, _mm512_cmp_pd_mask(g, _mm512_setzero_pd(), _CMP_NGT_UQ),
                                 _mm512_setzero_si512());
  }
  ZC_AVX512 __attribute__((always_inline)) static __mmask8 Entered8(__mmask8 up, __m512d lo,
                                                                    __m512d hi, __m512d c) {
    return static_cast<__mmask8>((up & _mm512_cmp_pd_mask(c, lo, _CMP_GE_OQ)) |
                                 (~up & _mm512_cmp_pd_mask(c, hi, _CMP_LE_OQ)));
  }
  ZC_AVX512 __attribute__((always_inline)) static __mmask8 Exited8(__mmask8 up, __m512d lo,
                                                                   __m512d hi, __m512d c) {
    return static_cast<__mmask8>((up & _mm512_cmp_pd_mask(c, hi, _CMP_GT_OQ)) |
                                 (~up & _mm512_cmp_pd_mask(c, lo, _CMP_LT_OQ)));
  }

  // VoxelRange of the voxel rays (RayCoords::AsVoxelRay) of lanes `has` (the others get an
  // empty range): per axis the slab guesses and FirstTrue's first check (the guess's predicate
  // true, the one before false) in vectors, eight rays at a time; a ray whose guesses fail a
  // check takes SampleIndexRange itself. The same ranges.
  ZC_AVX512 void SampleIndexRanges16(const Ray* rays, unsigned has, SampleRange* range) const {
    const Vec3d& lo_box = vox_lo;
    const Vec3d& box_hi = vox_hi;
    const double delta = 1.0;
    const __m512d delta_v = _mm512_set1_pd(delta), zero = _mm512_setzero_pd(),
                  one_d = _mm512_set1_pd(1.0);
    const __m512i zero_i = _mm512_setzero_si512(), one_i = _mm512_set1_epi64(1);
    for (int o = 0; o < 16; o += 8) {
      __m512i first = zero_i, last = _mm512_set1_epi64(int64_t{1} << 52);
      unsigned fail = 0, empty = 0;
      for (int i = 0; i < 3; ++i) {
        alignas(64) double ov[8], wv[8];
        for (int j = 0; j < 8; ++j) {
          ov[j] = rays[o + j].origin[i];
          wv[j] = rays[o + j].dir[i];
        }
        const __m512d ori = _mm512_load_pd(ov), w = _mm512_load_pd(wv);
        const __m512d lo = _mm512_set1_pd(lo_box[i]), hi = _mm512_set1_pd(box_hi[i]);
        const __mmask8 still = _mm512_cmp_pd_mask(w, zero, _CMP_EQ_OQ),
                       up = _mm512_cmp_pd_mask(w, zero, _CMP_GT_OQ);
        const auto moving = static_cast<__mmask8>(~still);
        // w == 0: every sample sits at o (SampleIndexRange's first case).
        empty |= still & ~static_cast<unsigned>(_mm512_cmp_pd_mask(ori, lo, _CMP_GE_OQ) &
                                                _mm512_cmp_pd_mask(ori, hi, _CMP_LE_OQ));
        const __m512d enter_plane = _mm512_mask_blend_pd(up, hi, lo),
                      exit_plane = _mm512_mask_blend_pd(up, lo, hi);
        const __m512d inv = _mm512_div_pd(one_d, _mm512_mul_pd(w, delta_v));
        const __m512i g1 =
            ClampGuess8(_mm512_roundscale_pd(_mm512_mul_pd(_mm512_sub_pd(enter_plane, ori), inv),
                                             _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC));
        const __m512i g2 = ClampGuess8(
            _mm512_add_pd(_mm512_roundscale_pd(_mm512_mul_pd(_mm512_sub_pd(exit_plane, ori), inv),
                                               _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC),
                          one_d));
        const __m512i g1m = _mm512_sub_epi64(g1, one_i), g2m = _mm512_sub_epi64(g2, one_i);
        const unsigned ok1 =
            Entered8(up, lo, hi, Coord8(ori, w, delta_v, g1)) &
            (_mm512_cmpeq_epi64_mask(g1, zero_i) |
             ~static_cast<unsigned>(Entered8(up, lo, hi, Coord8(ori, w, delta_v, g1m))));
        const unsigned ok2 =
            Exited8(up, lo, hi, Coord8(ori, w, delta_v, g2)) &
            (_mm512_cmpeq_epi64_mask(g2, zero_i) |
             ~static_cast<unsigned>(Exited8(up, lo, hi, Coord8(ori, w, delta_v, g2m))));
        fail |= moving & ~(ok1 & ok2) & 0xFFu;
        first = _mm512_mask_max_epi64(first, moving, first, g1);
        last = _mm512_mask_min_epi64(last, moving, last, g2m);
      }
      alignas(64) int64_t f[8], l8[8];
      _mm512_store_si512(f, first);
      _mm512_store_si512(l8, last);
      for (int j = 0; j < 8; ++j) {
        const int l = o + j;
        if (!(has >> l & 1))
          range[l] = {};
        else if (fail >> j & 1)
          range[l] = SampleIndexRange(rays[l], lo_box, box_hi, delta);
        else if ((empty >> j & 1) || f[j] > l8[j])
          range[l] = {};
        else
          range[l] = {f[j], l8[j]};
      }
    }
  }

  // Whether the base voxels of samples kk (lanes o..o + 7) lie in the lazy lanes' regions:
  // Split3Sse2's operations per lane.
  ZC_AVX512 __attribute__((always_inline)) __mmask8 InsideRegions8(const Lanes<16>& p, int o,
                                                                   __m512i kk) const {
    const __m512d kd = _mm512_cvtepi64_pd(kk), zero = _mm512_setzero_pd();
    __mmask8 in = 0xFF;
    for (int a = 0; a < 3; ++a) {
      __m512d q = _mm512_add_pd(_mm512_load_pd(p.q0[a] + o),
                                _mm512_mul_pd(kd, _mm512_load_pd(p.dq[a] + o)));
      q = _mm512_min_pd(_mm512_set1_pd(top[a]), _mm512_max_pd(zero, q));
      const __m256i b = _mm512_cvttpd_epi32(q);
      in = _mm256_mask_cmpge_epi32_mask(
          in, b, _mm256_load_si256(reinterpret_cast<const __m256i*>(p.skip_lo[a] + o)));
      in = _mm256_mask_cmplt_epi32_mask(
          in, b, _mm256_load_si256(reinterpret_cast<const __m256i*>(p.skip_hi[a] + o)));
    }
    return in;
  }
  // EndLazySkips for sixteen lanes at once: RegionEnd's guess and its check (the guess's sample
  // inside, the next outside or past the ray's last) in vectors; a lane whose guess fails the
  // check takes RegionEnd itself. The same ends.
  ZC_AVX512 void EndLazySkips16(Lanes<16>* p) {
    const int64_t k = p->Absolute(p->k);
    const __m512i k_i = _mm512_set1_epi64(k), one = _mm512_set1_epi64(1);
    const __m512d k_d = _mm512_set1_pd(static_cast<double>(k)), zero = _mm512_setzero_pd();
    alignas(64) int64_t ends[16];
    unsigned exact = 0;
    for (int o = 0; o < 16; o += 8) {
      const __m512i last = _mm512_add_epi64(
          _mm512_set1_epi64(p->k0),
          _mm512_cvtepi32_epi64(_mm256_load_si256(reinterpret_cast<const __m256i*>(p->last + o))));
      __m512d cross = _mm512_cvtepi64_pd(last);
      for (int a = 0; a < 3; ++a) {
        const __m512d d = _mm512_load_pd(p->dq[a] + o), q0 = _mm512_load_pd(p->q0[a] + o),
                      inv = _mm512_load_pd(p->idq[a] + o);
        const __m512d lo = _mm512_cvtepi32_pd(
                          _mm256_load_si256(reinterpret_cast<const __m256i*>(p->skip_lo[a] + o))),
                      hi = _mm512_cvtepi32_pd(
                          _mm256_load_si256(reinterpret_cast<const __m256i*>(p->skip_hi[a] + o)));
        const __mmask8 up = _mm512_cmp_pd_mask(d, zero, _CMP_GT_OQ) &
                            _mm512_cmp_pd_mask(hi, _mm512_set1_pd(top[a]), _CMP_LE_OQ);
        const __mmask8 down =
            _mm512_cmp_pd_mask(d, zero, _CMP_LT_OQ) & _mm512_cmp_pd_mask(lo, zero, _CMP_GT_OQ);
        cross = _mm512_mask_min_pd(cross, up, _mm512_mul_pd(_mm512_sub_pd(hi, q0), inv), cross);
        cross = _mm512_mask_min_pd(cross, down, _mm512_mul_pd(_mm512_sub_pd(lo, q0), inv), cross);
      }
      cross = _mm512_roundscale_pd(cross, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
      const __m512i g = _mm512_mask_blend_epi64(_mm512_cmp_pd_mask(cross, k_d, _CMP_GE_OQ), k_i,
                                                _mm512_cvttpd_epi64(cross));
      const __mmask8 ok = InsideRegions8(*p, o, g) &
                          (_mm512_cmpeq_epi64_mask(g, last) |
                           static_cast<__mmask8>(~InsideRegions8(*p, o, _mm512_add_epi64(g, one))));
      _mm512_store_si512(ends + o, g);
      exact |= static_cast<unsigned>(ok) << o;
    }
    for (unsigned z = p->lazy; z; z &= z - 1) {
      const int l = std::countr_zero(z);
      int64_t end = ends[l];
      if (!(exact >> l & 1)) {
        const int64_t lo[3] = {p->skip_lo[0][l], p->skip_lo[1][l], p->skip_lo[2][l]};
        const int64_t hi[3] = {p->skip_hi[0][l], p->skip_hi[1][l], p->skip_hi[2][l]};
        end = RegionEnd(p->rc[l], k, p->Absolute(p->last[l]), lo, hi);
      }
      p->skipped += static_cast<uint64_t>(end - k + 1);
      p->next[l] = static_cast<int32_t>(end + 1 - p->k0);
    }
  }

  // RenderPacket on sixteen lanes (4 × 4 pixels) in 512-bit vectors, lane masks in mask
  // registers; the same operations lane by lane (no FMA).
  ZC_AVX512 void RenderPacketAvx512(const PacketRect& r) {
    constexpr int L = 16;
    Lanes<L> p;
    if (!StartLanes(&p, r)) return RenderRaysOfPacket(r);
    const BakedTransferFunction::View table = scene.table().view();
    const __m512d zero_d = _mm512_setzero_pd();
    __m512d top_d[3];
    __m512i cur_v[3];
    for (int a = 0; a < 3; ++a) {
      top_d[a] = _mm512_set1_pd(top[a]);
      cur_v[a] = _mm512_set1_epi32(-1);
    }
    __m512 acc_r = _mm512_setzero_ps(), acc_g = acc_r, acc_b = acc_r, acc_a = acc_r;
    const __m512 one = _mm512_set1_ps(1.0f),
                 ert_v = _mm512_set1_ps(ert_enabled ? static_cast<float>(scene.request().ert)
                                                    : INFINITY);
    const __m512 vmin_v = _mm512_set1_ps(table.vmin_f), inv_v = _mm512_set1_ps(table.inv_width);
    const __m512 entries_f_v = _mm512_set1_ps(table.entries_f);
    const __m512i entries_max = _mm512_set1_epi32(table.entries - 1);
    const __m512i clear_v = _mm512_set1_epi32(clear_entries);
    const __m512i three = _mm512_set1_epi32(3);
    const __m512i parts_read =
        _mm512_broadcast_i32x4(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(kPartsRead)));
    __m512i parts_v = _mm512_load_si512(p.parts);
    __m512i brick_v = _mm512_set1_epi32(zero_brick);
    __m512i next_v = _mm512_load_si512(p.next), last_v = _mm512_load_si512(p.last);
    __m512i skip_lo_v[3], skip_hi_v[3];  // the lazy lanes' regions
    for (int a = 0; a < 3; ++a) skip_lo_v[a] = skip_hi_v[a] = _mm512_setzero_si512();
    for (;;) {
      const __m512i k_v = _mm512_set1_epi32(p.k);
      const auto in_range = static_cast<__mmask16>(
          ~(_mm512_cmpgt_epi32_mask(k_v, last_v) | _mm512_cmpgt_epi32_mask(next_v, k_v)));
      if (!in_range) {
        p.lazy = 0;
        if (!ResumeLanes(&p)) break;
        continue;
      }
      const __m512d kd = _mm512_set1_pd(static_cast<double>(p.Absolute(p.k)));
      __m512i base_v[3];
      __m512 frac_v[3];
      __mmask16 same = 0xFFFF;
      for (int a = 0; a < 3; ++a) {
        __m512d lo =
            _mm512_add_pd(_mm512_load_pd(p.q0[a]), _mm512_mul_pd(kd, _mm512_load_pd(p.dq[a])));
        __m512d hi = _mm512_add_pd(_mm512_load_pd(p.q0[a] + 8),
                                   _mm512_mul_pd(kd, _mm512_load_pd(p.dq[a] + 8)));
        lo = _mm512_min_pd(top_d[a], _mm512_max_pd(zero_d, lo));
        hi = _mm512_min_pd(top_d[a], _mm512_max_pd(zero_d, hi));
        const __m256i ilo = _mm512_cvttpd_epi32(lo), ihi = _mm512_cvttpd_epi32(hi);
        base_v[a] = _mm512_inserti64x4(_mm512_castsi256_si512(ilo), ihi, 1);
        const __m256 flo = _mm512_cvtpd_ps(_mm512_sub_pd(lo, _mm512_cvtepi32_pd(ilo)));
        const __m256 fhi = _mm512_cvtpd_ps(_mm512_sub_pd(hi, _mm512_cvtepi32_pd(ihi)));
        frac_v[a] = _mm512_insertf32x8(_mm512_castps256_ps512(flo), fhi, 1);
        same &= _mm512_cmpeq_epi32_mask(_mm512_srai_epi32(base_v[a], 2), cur_v[a]);
      }
      if (p.lazy) {  // the lazy lanes still inside their regions skip on
        __mmask16 inside = static_cast<__mmask16>(p.lazy) & in_range;
        for (int a = 0; a < 3; ++a) {
          inside = _mm512_mask_cmpge_epi32_mask(inside, base_v[a], skip_lo_v[a]);
          inside = _mm512_mask_cmplt_epi32_mask(inside, base_v[a], skip_hi_v[a]);
        }
        p.lazy = inside;
      }
      p.act = in_range & ~p.lazy;
      if (const unsigned changed = ~static_cast<unsigned>(same) & p.act) {
        alignas(64) int32_t base[3][L];
        for (int a = 0; a < 3; ++a) _mm512_store_si512(base[a], base_v[a]);
        const unsigned entered = EnterCells<L, true>(&p, changed, base);
        for (int a = 0; a < 3; ++a)
          cur_v[a] = _mm512_mask_mov_epi32(cur_v[a], static_cast<__mmask16>(entered),
                                           _mm512_srai_epi32(base_v[a], 2));
        for (unsigned e = entered; e; e &= e - 1) {
          const int l = std::countr_zero(e);
          const auto bit = static_cast<__mmask16>(1u << l);
          brick_v = _mm512_mask_set1_epi32(brick_v, bit, p.brick[l]);
          parts_v = _mm512_mask_set1_epi32(parts_v, bit, p.parts[l]);
        }
        for (unsigned sk = changed & ~entered; sk; sk &= sk - 1) {  // lazy from here
          const int l = std::countr_zero(sk);
          const auto bit = static_cast<__mmask16>(1u << l);
          for (int a = 0; a < 3; ++a) {
            skip_lo_v[a] = _mm512_mask_set1_epi32(skip_lo_v[a], bit, p.skip_lo[a][l]);
            skip_hi_v[a] = _mm512_mask_set1_epi32(skip_hi_v[a], bit, p.skip_hi[a][l]);
          }
        }
      }
      if (!p.act) {  // every lane in range skips: end their skips, on to the next sample taken
        EndLazySkips16(&p);
        for (unsigned z = p.lazy; z; z &= z - 1) {
          const int l = std::countr_zero(z);
          next_v = _mm512_mask_set1_epi32(next_v, static_cast<__mmask16>(1u << l), p.next[l]);
        }
        p.lazy = 0;
        if (!ResumeLanes(&p)) break;
        continue;
      }
      p.skipped += static_cast<uint64_t>(std::popcount(p.lazy));  // they skip sample k
      const auto taking = static_cast<__mmask16>(p.act);
      p.samples += static_cast<uint64_t>(std::popcount(p.act));
      const __m512i ox = _mm512_and_si512(base_v[0], three),
                    oy = _mm512_and_si512(base_v[1], three),
                    oz = _mm512_and_si512(base_v[2], three);
      if (p.act & ~p.whole) {
        const __m512i pattern = _mm512_or_si512(
            _mm512_srli_epi32(_mm512_movm_epi32(_mm512_cmpeq_epi32_mask(ox, three)), 31),
            _mm512_or_si512(
                _mm512_slli_epi32(
                    _mm512_srli_epi32(_mm512_movm_epi32(_mm512_cmpeq_epi32_mask(oy, three)), 31),
                    1),
                _mm512_slli_epi32(
                    _mm512_srli_epi32(_mm512_movm_epi32(_mm512_cmpeq_epi32_mask(oz, three)), 31),
                    2)));
        const __m512i missing =
            _mm512_andnot_si512(parts_v, _mm512_shuffle_epi8(parts_read, pattern));
        if (const unsigned lanes = _mm512_mask_test_epi32_mask(taking, missing, missing)) {
          alignas(64) int32_t b[3][L];
          for (int a = 0; a < 3; ++a) _mm512_store_si512(b[a], base_v[a]);
          FillLaneParts(&p, lanes, b);
          for (unsigned e = lanes; e; e &= e - 1) {
            const int l = std::countr_zero(e);
            parts_v = _mm512_mask_set1_epi32(parts_v, static_cast<__mmask16>(1u << l), p.parts[l]);
          }
        }
      }
      const __m512i yz = _mm512_add_epi32(oy, _mm512_add_epi32(_mm512_slli_epi32(oz, 2), oz));
      const __m512i off = _mm512_add_epi32(ox, _mm512_add_epi32(_mm512_slli_epi32(yz, 2), yz));
      alignas(64) int32_t at[L];
      _mm512_store_si512(at, _mm512_add_epi32(brick_v, off));
      __m512 c1v[4], c2v[4];
      LoadCorners16(bricks, at, c1v, c2v);
      const __m512 fx = frac_v[0], fy = frac_v[1], fz = frac_v[2];
      const __m512 c00 = _mm512_add_ps(c1v[0], _mm512_mul_ps(_mm512_sub_ps(c1v[1], c1v[0]), fx));
      const __m512 c10 = _mm512_add_ps(c1v[2], _mm512_mul_ps(_mm512_sub_ps(c1v[3], c1v[2]), fx));
      const __m512 c01 = _mm512_add_ps(c2v[0], _mm512_mul_ps(_mm512_sub_ps(c2v[1], c2v[0]), fx));
      const __m512 c11 = _mm512_add_ps(c2v[2], _mm512_mul_ps(_mm512_sub_ps(c2v[3], c2v[2]), fx));
      const __m512 c0 = _mm512_add_ps(c00, _mm512_mul_ps(_mm512_sub_ps(c10, c00), fy));
      const __m512 c1 = _mm512_add_ps(c01, _mm512_mul_ps(_mm512_sub_ps(c11, c01), fy));
      const __m512 value = _mm512_add_ps(c0, _mm512_mul_ps(_mm512_sub_ps(c1, c0), fz));
      __m512 pos = _mm512_mul_ps(_mm512_sub_ps(value, vmin_v), inv_v);
      pos = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask(pos, _mm512_setzero_ps(), _CMP_GE_OQ), pos);
      pos = _mm512_min_ps(entries_f_v, pos);
      const __m512i idx = _mm512_min_epi32(_mm512_cvttps_epi32(pos), entries_max);
      if (!_mm512_mask_cmpge_epi32_mask(taking, idx, clear_v)) {  // as RenderPacket
        ++p.k;
        continue;
      }
      alignas(64) int32_t idxs[L];
      _mm512_store_si512(idxs, idx);
      __m512 rgba[4];
      LoadEntries16(table.steps, idxs, _mm512_sub_ps(pos, _mm512_cvtepi32_ps(idx)), rgba);
      const __m512 w =
          _mm512_maskz_mov_ps(taking, _mm512_mul_ps(_mm512_sub_ps(one, acc_a), rgba[3]));
      acc_r = _mm512_add_ps(acc_r, _mm512_mul_ps(w, rgba[0]));
      acc_g = _mm512_add_ps(acc_g, _mm512_mul_ps(w, rgba[1]));
      acc_b = _mm512_add_ps(acc_b, _mm512_mul_ps(w, rgba[2]));
      acc_a = _mm512_add_ps(acc_a, w);
      if (const unsigned stop = _mm512_mask_cmp_ps_mask(taking, acc_a, ert_v, _CMP_GE_OQ)) {
        StopLanes(&p, stop);
        last_v = _mm512_mask_set1_epi32(last_v, static_cast<__mmask16>(stop), -1);
      }
      ++p.k;
    }
    alignas(64) float sums[4][L];
    _mm512_store_ps(sums[0], acc_r);
    _mm512_store_ps(sums[1], acc_g);
    _mm512_store_ps(sums[2], acc_b);
    _mm512_store_ps(sums[3], acc_a);
    FinishLanes(p, sums, r);
  }
#undef ZC_AVX512
#pragma GCC diagnostic pop
#endif
#endif

  // Two-sided Blinn–Phong with a headlight (docs/design.md §3): light and eye along −ω, so h = −ω.
  // Shades the sample at voxel coordinates q: g_q = central differences one voxel along each
  // index axis, halved; the world gradient A⁻ᵀ·g_q gives the normal (docs/design.md §3).
  void Shade(const Vec3d& q, const Vec3d& dir, float* r, float* g, float* b) {
    Vec3d grad_q;
    for (int a = 0; a < 3; ++a) {
      Vec3d plus = q, minus = q;
      plus[a] += 1.0;
      minus[a] -= 1.0;
      grad_q[a] = (static_cast<double>(ValueAt(plus)) - ValueAt(minus)) * 0.5;
    }
    const Vec3d world = frame.WorldGradient(grad_q);
    const float grad[3] = {static_cast<float>(world.x), static_cast<float>(world.y),
                           static_cast<float>(world.z)};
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
  const WorldFrame& frame;
  std::array<int64_t, 3> cell_grid{};
  Vec3d vox_lo, vox_hi;     // the box in voxel coordinates: [−½, n − ½]³
  int64_t* keys = nullptr;  // the thread's BrickCache
  uint8_t* parts = nullptr;
  size_t last_slot = 0, cur_slot = 0;
  float* bricks = nullptr;
  int32_t zero_brick = 0;  // the zero brick's offset in bricks
  size_t mask = 0;
  int64_t last_key = -1;
  const float* last_brick = nullptr;
  int packet_lanes =
      1;  // 16: RenderPacketAvx512, 8: RenderPacketAvx2, 4: RenderPacket, 1: RenderPixel
  size_t lane_slot[kMaxLanes] = {};  // a packet's lanes: the brick slot each reads
  std::array<int64_t, 3> bc{};
  double top[3] = {0, 0, 0};  // n − 1 per axis: the clamp of voxel coordinates
  bool narrow = true;         // every dimension fits the 32-bit conversion of Split3Sse2
  int64_t cur_cell_xyz[3] = {-1, -1, -1};
  const float* cur_brick = nullptr;
  bool ert_enabled = true;
  int32_t clear_entries = 0;  // table entries below it give α = 0 (the packet kernels)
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
    // Packets of 4 × 4 pixels (AVX-512), 4 × 2 (AVX2) or 2 × 2 (SSE4.1): compact, so their rays
    // stay together.
    if (const int lanes = impl_->packet_lanes; lanes > 1) {
      const int pw = lanes >= 8 ? 4 : 2, ph = lanes == 16 ? 4 : 2;
      const size_t stride = static_cast<size_t>(rect.width()) * ch;
      for (int x = rect.x0; x < rect.x1; x += pw) {
        const Impl::PacketRect packet{
            x,
            y,
            std::min(pw, rect.x1 - x),
            std::min(ph, rect.y1 - y),
            pw,
            pixels + (y - rect.y0) * stride + static_cast<size_t>(x - rect.x0) * ch,
            stride,
            ch};
#if ZC_RENDER_AVX2
        if (lanes == 16) {
          impl_->RenderPacketAvx512(packet);
          continue;
        }
        if (lanes == 8) {
          impl_->RenderPacketAvx2(packet);
          continue;
        }
#endif
        impl_->RenderPacket(packet);
      }
      y += ph - 1;  // the packets took ph rows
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
