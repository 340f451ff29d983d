// Internal to the packet kernel: the scalar side of a packet of L rays (their coordinates,
// ranges, skips, bricks, and which lanes take sample k), written once for every width. Sample
// indices are kept relative to k0 (the packet's first) in 32 bits, so the kernel finds the
// lanes taking sample k with two vector compares: lane l takes it when next[l] ≤ k ≤ last[l].
// A skip moves next[l] past the region; early termination sets last[l] to −1.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>

#include "common/render/march_context.h"
#include "common/render/ray_march.h"

namespace zc::render {

// A packet whose rays' sample indices span this many or more is traced ray by ray.
int64_t PacketIndexSpan();

template <int L>
struct PacketLanes {
  static_assert(L <= Bricks::kLaneSlots, "a private brick slot per lane");
  RayCoords rc[L];
  alignas(64) double q0[3][L], dq[3][L];  // rc by axis, for vector loads
  alignas(64) int32_t next[L], last[L];   // a lane takes samples k0 + next..k0 + last
  // The lane's current brick as its first voxel's index (slot · 125; the zero brick before its
  // first cell). Idle lanes read it too, weight 0: no choice per step of what to read (its
  // values are finite, and even a NaN or infinity would give a finite table position).
  alignas(64) int32_t brick[L];
  alignas(64) int32_t parts[L];  // the parts of the lane's brick holding values
  alignas(64) double idq[3][L];  // rc's inv_dq by axis (where a skip ends, as a guess)
  alignas(64) float dir[3][L];   // the rays' world directions in float (shading)
  // Lazy skips: lanes `lazy` skip while their base voxel stays in the invisible region
  // [skip_lo, skip_hi) they entered, which each step's own coordinates tell, instead of
  // searching for its end at once; the search runs when no lane takes a sample (the packet
  // then jumps ahead), for all lanes together. The same samples, skips and counts.
  alignas(64) int32_t skip_lo[3][L], skip_hi[3][L];
  unsigned lazy = 0;
  size_t slot[L];          // the brick slot each lane reads
  unsigned act = 0;        // lanes taking sample k
  unsigned whole = 0;      // lanes whose brick holds every part: nothing to check
  unsigned gradients = 0;  // lanes whose brick's central differences are computed
  int64_t k0 = 0;
  int32_t k = 0;  // relative to k0
  uint64_t samples = 0, skipped = 0;
  int64_t Absolute(int32_t rel) const { return k0 + rel; }
};

// The lanes' rays: lane l is the packet's pixel l, an unused lane lane 0's ray (a packet's
// first pixel is always in the tile: finite coordinates, never taken). Returns the lanes with
// a pixel.
template <int L>
unsigned PrepareLanes(MarchContext& m, PacketLanes<L>* p, const PacketRect& r) {
  unsigned has = 0;
  const int32_t zero_brick = static_cast<int32_t>(Bricks::ZeroSlot() * kBrickVoxels);
  for (int l = 0; l < L; ++l) {
    if (r.Has(l)) has |= 1u << l;
    const int src = r.Has(l) ? l : 0;
    const Ray ray = m.camera.PixelRay(r.X(src), r.Y(src));
    p->rc[l] = m.frame.CoordsOf(ray);
    for (int a = 0; a < 3; ++a) {
      p->q0[a][l] = p->rc[l].q0[a];
      p->dq[a][l] = p->rc[l].dq[a];
      p->idq[a][l] = p->rc[l].inv_dq[a];
      p->dir[a][l] = static_cast<float>(ray.dir[a]);
    }
    p->brick[l] = zero_brick;
    p->parts[l] = kAllParts;
    p->slot[l] = SIZE_MAX;
  }
  return has;
}

// The lanes' sample ranges (SampleIndexRange of their voxel rays; empty for unused lanes). False
// when a lane's range does not fit the 32-bit relative indices (2^31 samples on one ray): the
// caller then traces the rays one by one.
template <int L>
bool StartLanes(PacketLanes<L>* p, const SampleRange* range) {
  int64_t k0 = INT64_MAX;
  for (int l = 0; l < L; ++l)
    if (range[l].first <= range[l].last) k0 = std::min(k0, range[l].first);
  if (k0 == INT64_MAX) k0 = 0;
  p->k0 = k0;
  const int64_t span = PacketIndexSpan();
  for (int l = 0; l < L; ++l) {
    p->next[l] = 0;
    p->last[l] = -1;
    if (range[l].first > range[l].last) continue;
    if (range[l].last - k0 >= span) return false;
    p->next[l] = static_cast<int32_t>(range[l].first - k0);
    p->last[l] = static_cast<int32_t>(range[l].last - k0);
  }
  p->k = 0;
  p->whole = p->gradients = (1u << L) - 1;
  p->lazy = 0;
  return true;
}

// No lane takes sample k: on to the first sample a lane takes. False once every lane is done.
template <int L>
bool ResumeLanes(PacketLanes<L>* p) {
  int32_t resume = INT32_MAX;
  for (int l = 0; l < L; ++l)
    if (p->next[l] > p->k && p->next[l] <= p->last[l]) resume = std::min(resume, p->next[l]);
  p->k = resume;
  return resume != INT32_MAX;
}

// The brick of cell (cx, cy, cz) for lane l, never evicting a brick another lane reads: on a
// miss whose slot another lane holds, the lane's private slot takes it.
template <int L>
size_t LaneBrick(MarchContext& m, PacketLanes<L>* p, int l, int64_t key, int64_t cx, int64_t cy,
                 int64_t cz) {
  size_t slot = m.bricks.HashSlot(key);
  if (!m.bricks.Holds(slot, key)) {
    for (int j = 0; j < L; ++j)
      if (j != l && p->slot[j] == slot) slot = Bricks::LaneSlot(l);
    m.bricks.Assemble(slot, key, cx, cy, cz);
  }
  p->slot[l] = slot;
  return slot;
}

// Lanes `changed` took sample k in another cell than their current one (base: voxel
// coordinates by axis). An invisible cell starts a lazy skip of the invisible region holding
// it; a visible one becomes current. Returns the lanes whose new cell is visible.
template <int L, bool kShade>
unsigned EnterCells(MarchContext& m, PacketLanes<L>* p, unsigned changed,
                    const int32_t (*base)[L]) {
  unsigned entered = 0;
  for (; changed; changed &= changed - 1) {
    const int l = std::countr_zero(changed);
    const unsigned bit = 1u << l;
    const int64_t cx = base[0][l] >> 2, cy = base[1][l] >> 2, cz = base[2][l] >> 2;
    const int64_t key = m.bricks.CellKey(cx, cy, cz);
    if (const int shift = m.invisible_shift[key]) {
      for (int a = 0; a < 3; ++a) {
        p->skip_lo[a][l] = (base[a][l] >> shift) << shift;
        p->skip_hi[a][l] = p->skip_lo[a][l] + (1 << shift);
      }
      p->lazy |= bit;
      p->act &= ~bit;
      continue;
    }
    entered |= bit;
    const size_t slot = LaneBrick(m, p, l, key, cx, cy, cz);
    p->brick[l] = static_cast<int32_t>(slot * kBrickVoxels);
    p->parts[l] = m.bricks.parts(slot);
    p->whole = m.bricks.parts(slot) == kAllParts ? p->whole | bit : p->whole & ~bit;
    p->gradients =
        !m.shade || m.bricks.HasGradients(slot) ? p->gradients | bit : p->gradients & ~bit;
  }
  return entered;
}

// The lazy lanes' skips end: `ends[l]` is lane l's last sample in its region when bit l of
// `exact` says the guess checked out, else RegionEnd finds it. Their next sample follows.
template <int L>
void EndLazySkips(MarchContext& m, PacketLanes<L>* p, const double* ends, unsigned exact) {
  const int64_t k = p->Absolute(p->k);
  for (unsigned z = p->lazy; z; z &= z - 1) {
    const int l = std::countr_zero(z);
    int64_t end = static_cast<int64_t>(ends[l]);
    if (!(exact >> l & 1)) {
      const int64_t lo[3] = {p->skip_lo[0][l], p->skip_lo[1][l], p->skip_lo[2][l]};
      const int64_t hi[3] = {p->skip_hi[0][l], p->skip_hi[1][l], p->skip_hi[2][l]};
      end = RegionEnd(m, p->rc[l], k, p->Absolute(p->last[l]), lo, hi);
    }
    p->skipped += static_cast<uint64_t>(end - k + 1);
    p->next[l] = static_cast<int32_t>(end + 1 - p->k0);  // ≤ last + 1
  }
  p->lazy = 0;
}

// Lanes `lanes` (base voxels `base`) read parts of their brick that miss values: fill them.
template <int L>
void FillLaneParts(MarchContext& m, PacketLanes<L>* p, unsigned lanes, const int32_t (*base)[L]) {
  for (; lanes; lanes &= lanes - 1) {
    const int l = std::countr_zero(lanes);
    const int32_t bx = base[0][l], by = base[1][l], bz = base[2][l];
    const size_t slot = p->slot[l];
    m.bricks.EnsureParts(slot, bx >> 2, by >> 2, bz >> 2, PartsRead(bx, by, bz));
    p->parts[l] = m.bricks.parts(slot);
    if (m.bricks.parts(slot) == kAllParts) p->whole |= 1u << l;
  }
}

// Lanes `lanes` need the central differences of their bricks: compute those missing.
template <int L>
void FillLaneGradients(MarchContext& m, PacketLanes<L>* p, unsigned lanes,
                       const int32_t (*base)[L]) {
  for (; lanes; lanes &= lanes - 1) {
    const int l = std::countr_zero(lanes);
    const size_t slot = p->slot[l];
    if (!m.bricks.HasGradients(slot))
      m.bricks.BuildGradients(slot, base[0][l] >> 2, base[1][l] >> 2, base[2][l] >> 2);
    p->gradients |= 1u << l;
  }
}

// Lanes `lanes` took a sample with α′ > 0 in the cells of `base`.
template <int L>
void MarkLanesVisible(MarchContext& m, unsigned lanes, const int32_t (*base)[L]) {
  for (; lanes; lanes &= lanes - 1) {
    const int l = std::countr_zero(lanes);
    m.MarkVisible(base[0][l] >> 2, base[1][l] >> 2, base[2][l] >> 2);
  }
}

// The lanes of `stop` (A ≥ ert after sample k, taking it) stop there.
template <int L>
void StopLanes(MarchContext& m, PacketLanes<L>* p, unsigned stop) {
  m.counters.rays_terminated += static_cast<uint64_t>(std::popcount(stop));
  for (; stop; stop &= stop - 1) p->last[std::countr_zero(stop)] = -1;
}

// A packet's rays one by one, where its sample indices do not fit the lanes.
template <int L>
void MarchRaysOfPacket(MarchContext& m, const PacketRect& r) {
  ++m.counters.packets_traced_as_rays;
  float px[4];
  for (int l = 0; l < L; ++l) {
    if (!r.Has(l)) continue;
    MarchRay(m, r.X(l), r.Y(l), px);
    for (int c = 0; c < r.channels; ++c) r.Out(l)[c] = px[c];
  }
}

// The packet's pixels from its sums (C by channel and A, per lane).
template <int L>
void FinishLanes(MarchContext& m, const PacketLanes<L>& p, const float (*sums)[L],
                 const PacketRect& r) {
  m.counters.samples += p.samples;
  m.counters.samples_skipped += p.skipped;
  m.ForgetCurrentBrick();  // the one-ray march's: the lanes' bricks may have replaced it
  for (int l = 0; l < L; ++l)
    if (r.Has(l)) m.Finish(sums[0][l], sums[1][l], sums[2][l], sums[3][l], r.Out(l));
}

}  // namespace zc::render
