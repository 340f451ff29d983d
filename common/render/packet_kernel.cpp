// The packet kernel for every Highway target: foreach_target.h compiles this file once per
// instruction set (HWY_NAMESPACE), HWY_EXPORT + HWY_DYNAMIC_DISPATCH pick one at run time.
// Every target, EMU128 (portable C++) included: the tests compare each one's bits.
#ifndef HWY_COMPILE_ALL_ATTAINABLE
#define HWY_COMPILE_ALL_ATTAINABLE
#endif
// Highway disables EMU128 (portable C++, 4 lanes) under GCC < 12.3 for a vectorizer bug
// (GCC PR 106322) and falls back to HWY_SCALAR, whose single lane this kernel's pairs of
// vectors cannot split. Here EMU128 only runs where tests ask for it (x86-64-v2 and aarch64
// CPUs all have a native target), and the tests compare its every bit with the one-ray march.
#ifndef HWY_BROKEN_EMU128
#define HWY_BROKEN_EMU128 0
#endif
// The kernel's lane counts are compile-time (4, 8 or 16 floats): no scalable vectors.
#ifndef HWY_DISABLED_TARGETS
#define HWY_DISABLED_TARGETS \
  (HWY_SCALAR | HWY_SVE | HWY_SVE2 | HWY_SVE_256 | HWY_SVE2_128 | HWY_RVV)
#endif

#include "common/render/packet_kernel.h"

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <vector>

#include "common/render/march_context.h"
#include "common/render/packet_lanes.h"

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "common/render/packet_kernel.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace zc::render {
namespace HWY_NAMESPACE {
namespace {

namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU8 = hn::Repartition<uint8_t, DF>;
using DD = hn::Repartition<double, DF>;  // half the lanes, in doubles
using DHI = hn::Rebind<int32_t, DD>;
using DHF = hn::Rebind<float, DD>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using VD = hn::Vec<DD>;
constexpr int kL = static_cast<int>(hn::MaxLanes(DF()));

// kPartsRead by pattern, a 16-byte table for a byte shuffle.
alignas(16) constexpr uint8_t kPartsReadTable[16] = {kPartsRead[0], kPartsRead[1], kPartsRead[2],
                                                     kPartsRead[3], kPartsRead[4], kPartsRead[5],
                                                     kPartsRead[6], kPartsRead[7]};

// Lanes of a mask as bits (lane l: bit l), and back.
template <class D, class M>
HWY_INLINE unsigned Bits(D d, M m) {
  uint8_t b[8] = {};
  hn::StoreMaskBits(d, m, b);
  return static_cast<unsigned>(b[0]) | static_cast<unsigned>(b[1]) << 8;
}
template <class D>
HWY_INLINE auto MaskOf(D d, unsigned bits) {
  const uint8_t b[8] = {static_cast<uint8_t>(bits), static_cast<uint8_t>(bits >> 8)};
  return hn::LoadMaskBits(d, b);
}

// Block b (128 bits) of the result holds lane (lane0 + 4b)'s floats q[o0], q[o0 + 1], q[o1],
// q[o1 + 1], q = base + at[lane]: lanes lane0, lane0 + 4, ... share one vector until a
// transpose (Transpose4) sorts the values by kind.
template <class D>
HWY_INLINE hn::VFromD<D> GatherPairs(D d, const float* HWY_RESTRICT base,
                                     const int32_t* HWY_RESTRICT at, int lane0, int o0, int o1) {
  if constexpr (hn::MaxLanes(D()) == 4) {
    const hn::Half<D> d2;
    const float* q = base + at[lane0];
    return hn::Combine(d, hn::LoadU(d2, q + o1), hn::LoadU(d2, q + o0));
  } else {
    const hn::Half<D> dh;
    constexpr int kBlocks = static_cast<int>(hn::MaxLanes(hn::Half<D>())) / 4;
    return hn::Combine(d, GatherPairs(dh, base, at, lane0 + 4 * kBlocks, o0, o1),
                       GatherPairs(dh, base, at, lane0, o0, o1));
  }
}
// The same with lane (lane0 + 4b)'s four floats base[at[lane] + o ..].
template <class D>
HWY_INLINE hn::VFromD<D> GatherQuads(D d, const float* HWY_RESTRICT base,
                                     const int32_t* HWY_RESTRICT at, int lane0, int o) {
  if constexpr (hn::MaxLanes(D()) == 4) {
    return hn::LoadU(d, base + at[lane0] + o);
  } else {
    const hn::Half<D> dh;
    constexpr int kBlocks = static_cast<int>(hn::MaxLanes(hn::Half<D>())) / 4;
    return hn::Combine(d, GatherQuads(dh, base, at, lane0 + 4 * kBlocks, o),
                       GatherQuads(dh, base, at, lane0, o));
  }
}
// Transposes the 4 × 4 floats of each 128-bit block: block b of v[i] held lane 4b + i's values
// 0..3; afterwards block b of v[c] holds value c of lanes 4b .. 4b + 3 (lanes in order).
HWY_INLINE void Transpose4(DF d, VF* v) {
  const DD dd;
  const VF t0 = hn::InterleaveLower(d, v[0], v[1]), t1 = hn::InterleaveLower(d, v[2], v[3]);
  const VF t2 = hn::InterleaveUpper(d, v[0], v[1]), t3 = hn::InterleaveUpper(d, v[2], v[3]);
  v[0] = hn::BitCast(d, hn::InterleaveLower(dd, hn::BitCast(dd, t0), hn::BitCast(dd, t1)));
  v[1] = hn::BitCast(d, hn::InterleaveUpper(dd, hn::BitCast(dd, t0), hn::BitCast(dd, t1)));
  v[2] = hn::BitCast(d, hn::InterleaveLower(dd, hn::BitCast(dd, t2), hn::BitCast(dd, t3)));
  v[3] = hn::BitCast(d, hn::InterleaveUpper(dd, hn::BitCast(dd, t2), hn::BitCast(dd, t3)));
}

// The eight corners of every lane's sample in scalar bricks (at: each lane's base voxel):
// c[dx + 2·dy + 4·dz].
HWY_INLINE void ScalarCorners(DF d, const float* values, const int32_t* at, VF* c) {
  constexpr int sy = kBrickEdge, sz = kBrickEdge * kBrickEdge;
  HWY_UNROLL(4)
  for (int i = 0; i < 4; ++i) {
    c[i] = GatherPairs(d, values, at, i, 0, sy);
    c[4 + i] = GatherPairs(d, values, at, i, sz, sz + sy);
  }
  Transpose4(d, c);
  Transpose4(d, c + 4);
}
// The same in bricks of kStride floats per voxel (4: RGB and luma; 3: central differences),
// loaded four at a time: c[ch][dx + 2·dy + 4·dz] for the channels ch < kChannels.
template <int kStride, int kChannels>
HWY_INLINE void QuadCorners(DF d, const float* values, const int32_t* at, VF (*c)[8]) {
  HWY_UNROLL(8)
  for (int corner = 0; corner < 8; ++corner) {
    const int o =
        kStride * ((corner & 1) + kBrickEdge * ((corner >> 1 & 1) + kBrickEdge * (corner >> 2)));
    VF v[4];
    HWY_UNROLL(4)
    for (int i = 0; i < 4; ++i) v[i] = GatherQuads(d, values, at, i, o);
    Transpose4(d, v);
    for (int ch = 0; ch < kChannels; ++ch) c[ch][corner] = v[ch];
  }
}

HWY_INLINE VF Lerp(VF a, VF b, VF f) {
  return hn::Add(a, hn::Mul(hn::Sub(b, a), f));
}
// kernels::Trilinear on every lane.
HWY_INLINE VF Trilinear(const VF* c, VF fx, VF fy, VF fz) {
  const VF c00 = Lerp(c[0], c[1], fx), c10 = Lerp(c[2], c[3], fx);
  const VF c01 = Lerp(c[4], c[5], fx), c11 = Lerp(c[6], c[7], fx);
  return Lerp(Lerp(c00, c10, fy), Lerp(c01, c11, fy), fz);
}

// kernels::TableRgba's records on every lane (idx8: entry index · 8, tf: fraction) → r, g, b, α.
HWY_INLINE void TableRgba(DF d, const RgbaStep* steps, const int32_t* idx8, VF tf, VF* rgba) {
  const float* base = &steps[0].lo.r;
  rgba[0] = hn::Add(GatherQuads(d, base, idx8, 0, 0),
                    hn::Mul(GatherQuads(d, base, idx8, 0, 4), hn::Broadcast<0>(tf)));
  rgba[1] = hn::Add(GatherQuads(d, base, idx8, 1, 0),
                    hn::Mul(GatherQuads(d, base, idx8, 1, 4), hn::Broadcast<1>(tf)));
  rgba[2] = hn::Add(GatherQuads(d, base, idx8, 2, 0),
                    hn::Mul(GatherQuads(d, base, idx8, 2, 4), hn::Broadcast<2>(tf)));
  rgba[3] = hn::Add(GatherQuads(d, base, idx8, 3, 0),
                    hn::Mul(GatherQuads(d, base, idx8, 3, 4), hn::Broadcast<3>(tf)));
  Transpose4(d, rgba);
}

// kernels::Clamp01 on every lane.
HWY_INLINE VF Clamp01(DF d, VF v) {
  const VF zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  return hn::IfThenElse(hn::Lt(v, zero), zero, hn::IfThenElse(hn::Lt(one, v), one, v));
}

// kernels::Power on every lane.
HWY_INLINE VF Power(DF d, VF x, const kernels::ShadingTerms& s) {
  if (!s.integer_power) {
    HWY_ALIGN float lanes[kL];
    hn::Store(x, d, lanes);
    for (float& v : lanes) v = std::pow(v, s.shininess);
    return hn::Load(d, lanes);
  }
  VF result = hn::Set(d, 1.0f), base = x;
  for (unsigned e = s.power; e; e >>= 1) {
    if (e & 1) result = hn::Mul(result, base);
    base = hn::Mul(base, base);
  }
  return result;
}

// The shading's constants in vectors, set once per packet.
struct ShadeConstants {
  ShadeConstants(DF d, const MarchContext& m) : terms(m.shading) {
    for (int i = 0; i < 9; ++i) matrix[i] = hn::Set(d, m.gradient_matrix[static_cast<size_t>(i)]);
    ambient = hn::Set(d, terms.ambient);
    diffuse = hn::Set(d, terms.diffuse);
    specular = hn::Set(d, terms.specular);
  }
  const kernels::ShadingTerms& terms;
  VF matrix[9], ambient, diffuse, specular;
};

// kernels::GradientToWorld and kernels::Shade on the lanes of `shade`; the others keep rgb.
HWY_INLINE void Shade(DF d, const ShadeConstants& k, const VF* g, const VF* dir, hn::Mask<DF> shade,
                      VF* rgb) {
  VF w[3];
  for (int i = 0; i < 3; ++i)
    w[i] = hn::Add(hn::Add(hn::Mul(k.matrix[3 * i], g[0]), hn::Mul(k.matrix[3 * i + 1], g[1])),
                   hn::Mul(k.matrix[3 * i + 2], g[2]));
  const VF len =
      hn::Sqrt(hn::Add(hn::Add(hn::Mul(w[0], w[0]), hn::Mul(w[1], w[1])), hn::Mul(w[2], w[2])));
  shade = hn::And(shade, hn::And(hn::Gt(len, hn::Zero(d)), hn::Le(len, hn::Set(d, FLT_MAX))));
  const VF ndotl = hn::Abs(hn::Div(
      hn::Add(hn::Add(hn::Mul(w[0], dir[0]), hn::Mul(w[1], dir[1])), hn::Mul(w[2], dir[2])), len));
  const VF diffuse = hn::Add(k.ambient, hn::Mul(k.diffuse, ndotl));
  const VF spec = hn::Mul(k.specular, Power(d, ndotl, k.terms));
  for (int c = 0; c < 3; ++c)
    rgb[c] = hn::IfThenElse(shade, Clamp01(d, hn::Add(hn::Mul(rgb[c], diffuse), spec)), rgb[c]);
}

constexpr int kHalf = kL / 2;  // lanes per vector of doubles

// SampleIndexRange of the lanes' voxel rays (RayCoords::AsVoxelRay, one unit per sample) in
// the voxel box: per axis the slab guesses and FirstTrue's first check
// (the guess's predicate true, the one before false) in vectors, half the lanes per vector of
// doubles (indices below 2^52 are exact in them); a ray whose guess fails a check takes
// SampleIndexRange itself. The same ranges (SampleIndexRange's for every ray).
HWY_INLINE void SampleRanges(const MarchContext& m, const PacketLanes<kL>& p, unsigned has,
                             SampleRange* range) {
  const DD dd;
  const VD delta = hn::Set(dd, 1.0), zero = hn::Zero(dd), one = hn::Set(dd, 1.0);
  const VD kmax = hn::Set(dd, static_cast<double>(int64_t{1} << 52));
  // ClampIndexGuess of integral guesses: !(g > 0) → 0 (NaN too), g ≥ 2^52 → 2^52.
  const auto clamp = [&](VD g) { return hn::IfThenElseZero(hn::Gt(g, zero), hn::Min(g, kmax)); };
  for (int h = 0; h < 2; ++h) {
    VD first = zero, last = kmax;
    auto fail = hn::Lt(one, zero), empty = fail;
    for (int i = 0; i < 3; ++i) {
      const VD o = hn::Load(dd, p.q0[i] + h * kHalf), w = hn::Load(dd, p.dq[i] + h * kHalf);
      const VD lo = hn::Set(dd, m.box_min[i]), hi = hn::Set(dd, m.box_max[i]);
      const auto up = hn::Gt(w, zero), still = hn::Eq(w, zero), moving = hn::Not(still);
      const auto down = hn::Not(up);
      // w == 0: every sample sits at o.
      empty = hn::Or(empty, hn::AndNot(hn::And(hn::Ge(o, lo), hn::Le(o, hi)), still));
      const auto coord = [&](VD k) { return hn::Add(o, hn::Mul(w, hn::Mul(k, delta))); };
      const auto entered = [&](VD k) {
        const VD c = coord(k);
        return hn::Or(hn::And(up, hn::Ge(c, lo)), hn::And(down, hn::Le(c, hi)));
      };
      const auto exited = [&](VD k) {
        const VD c = coord(k);
        return hn::Or(hn::And(up, hn::Gt(c, hi)), hn::And(down, hn::Lt(c, lo)));
      };
      const VD inv = hn::Div(one, hn::Mul(w, delta));
      const VD g1 = clamp(hn::Ceil(hn::Mul(hn::Sub(hn::IfThenElse(up, lo, hi), o), inv)));
      const VD g2 =
          clamp(hn::Add(hn::Floor(hn::Mul(hn::Sub(hn::IfThenElse(up, hi, lo), o), inv)), one));
      const auto ok1 =
          hn::And(entered(g1), hn::Or(hn::Eq(g1, zero), hn::Not(entered(hn::Sub(g1, one)))));
      const auto ok2 =
          hn::And(exited(g2), hn::Or(hn::Eq(g2, zero), hn::Not(exited(hn::Sub(g2, one)))));
      fail = hn::Or(fail, hn::AndNot(hn::And(ok1, ok2), moving));
      first = hn::IfThenElse(moving, hn::Max(first, g1), first);
      last = hn::IfThenElse(moving, hn::Min(last, hn::Sub(g2, one)), last);
    }
    HWY_ALIGN double f[kHalf], l8[kHalf];
    hn::Store(first, dd, f);
    hn::Store(last, dd, l8);
    const unsigned failed = Bits(dd, fail), none = Bits(dd, empty);
    for (int j = 0; j < kHalf; ++j) {
      const int l = h * kHalf + j;
      if (!(has >> l & 1))
        range[l] = {};
      else if (failed >> j & 1)
        range[l] = SampleIndexRange(p.rc[l].AsVoxelRay(), m.box_min, m.box_max, 1.0);
      else if ((none >> j & 1) || f[j] > l8[j])
        range[l] = {};
      else
        range[l] = {static_cast<int64_t>(f[j]), static_cast<int64_t>(l8[j])};
    }
  }
}

// Whether the base voxels of samples kk (lanes h·kHalf ..) lie in the lazy lanes' regions:
// kernels::Split3's coordinates per lane.
HWY_INLINE auto InsideRegions(const MarchContext& m, const PacketLanes<kL>& p, int h, VD kk) {
  const DD dd;
  const DHI dhi;
  auto in = hn::Eq(kk, kk);
  for (int a = 0; a < 3; ++a) {
    VD q =
        hn::Add(hn::Load(dd, p.q0[a] + h * kHalf), hn::Mul(kk, hn::Load(dd, p.dq[a] + h * kHalf)));
    q = hn::Min(hn::Set(dd, m.top[a]), hn::Max(hn::Zero(dd), q));
    const VD b = hn::PromoteTo(dd, hn::DemoteTo(dhi, q));
    in = hn::And(in, hn::Ge(b, hn::PromoteTo(dd, hn::Load(dhi, p.skip_lo[a] + h * kHalf))));
    in = hn::And(in, hn::Lt(b, hn::PromoteTo(dd, hn::Load(dhi, p.skip_hi[a] + h * kHalf))));
  }
  return in;
}

// Where the lazy lanes' skips end (RegionEnd's guess from the region's faces and its check:
// the guess's sample inside, the next outside or past the ray's last), for all lanes at once;
// a lane whose guess fails the check takes RegionEnd itself (EndLazySkips).
HWY_INLINE void EndSkips(MarchContext& m, PacketLanes<kL>* p) {
  const DD dd;
  const DHI dhi;
  const VD k = hn::Set(dd, static_cast<double>(p->Absolute(p->k)));
  const VD k0 = hn::Set(dd, static_cast<double>(p->k0)), zero = hn::Zero(dd);
  const VD one = hn::Set(dd, 1.0);
  HWY_ALIGN double ends[kL];
  unsigned exact = 0;
  for (int h = 0; h < 2; ++h) {
    const VD last = hn::Add(k0, hn::PromoteTo(dd, hn::Load(dhi, p->last + h * kHalf)));
    VD cross = last;
    for (int a = 0; a < 3; ++a) {
      const VD d = hn::Load(dd, p->dq[a] + h * kHalf), q0 = hn::Load(dd, p->q0[a] + h * kHalf);
      const VD inv = hn::Load(dd, p->idq[a] + h * kHalf);
      const VD lo = hn::PromoteTo(dd, hn::Load(dhi, p->skip_lo[a] + h * kHalf));
      const VD hi = hn::PromoteTo(dd, hn::Load(dhi, p->skip_hi[a] + h * kHalf));
      const auto up = hn::And(hn::Gt(d, zero), hn::Le(hi, hn::Set(dd, m.top[a])));
      const auto down = hn::And(hn::Lt(d, zero), hn::Gt(lo, zero));
      cross = hn::IfThenElse(up, hn::Min(cross, hn::Mul(hn::Sub(hi, q0), inv)), cross);
      cross = hn::IfThenElse(down, hn::Min(cross, hn::Mul(hn::Sub(lo, q0), inv)), cross);
    }
    cross = hn::Floor(cross);
    const VD g = hn::IfThenElse(hn::Ge(cross, k), cross, k);
    const auto ok =
        hn::And(InsideRegions(m, *p, h, g),
                hn::Or(hn::Eq(g, last), hn::Not(InsideRegions(m, *p, h, hn::Add(g, one)))));
    hn::Store(g, dd, ends + h * kHalf);
    exact |= Bits(dd, ok) << (h * kHalf);
  }
  EndLazySkips(m, p, ends, exact);
}

// Coordinates of sample p.k on every lane (kernels::Split3): each axis's base voxel and
// fraction, half the lanes per vector of doubles.
template <int kL>
HWY_INLINE void SampleCoordinates(const PacketLanes<kL>& p, const VD* top_d, VI* base_v,
                                  VF* frac_v) {
  const DF df;
  const DI di;
  const DD dd;
  const DHI dhi;
  const DHF dhf;
  const VD zero_d = hn::Zero(dd);
  const VD kd = hn::Set(dd, static_cast<double>(p.Absolute(p.k)));
  for (int a = 0; a < 3; ++a) {
    VD lo = hn::Add(hn::Load(dd, p.q0[a]), hn::Mul(kd, hn::Load(dd, p.dq[a])));
    VD hi = hn::Add(hn::Load(dd, p.q0[a] + kL / 2), hn::Mul(kd, hn::Load(dd, p.dq[a] + kL / 2)));
    lo = hn::Min(top_d[a], hn::Max(zero_d, lo));
    hi = hn::Min(top_d[a], hn::Max(zero_d, hi));
    const auto ilo = hn::DemoteTo(dhi, lo), ihi = hn::DemoteTo(dhi, hi);
    base_v[a] = hn::Combine(di, ihi, ilo);
    frac_v[a] = hn::Combine(df, hn::DemoteTo(dhf, hn::Sub(hi, hn::PromoteTo(dd, ihi))),
                            hn::DemoteTo(dhf, hn::Sub(lo, hn::PromoteTo(dd, ilo))));
  }
}

// Shades the colours of the `seen` lanes: their bricks' central differences interpolated with
// the sample's own weights; lanes needing none read the zero brick's (and keep their colour).
HWY_INLINE void ShadeLanes(const MarchContext& m, const ShadeConstants& shade_constants,
                           const VF* dir, unsigned seen, VI voxel, VI brick_v, const VF* frac_v,
                           int32_t* at, VF* rgb) {
  const DF df;
  const DI di;
  const VI zero_voxel = hn::Set(di, static_cast<int32_t>(Bricks::ZeroSlot() * kBrickVoxels));
  const auto need = MaskOf(di, seen);
  const VI off = hn::Sub(voxel, brick_v);
  const VI g_voxel = hn::IfThenElse(need, voxel, hn::Add(zero_voxel, off));
  hn::Store(hn::Add(hn::ShiftLeft<1>(g_voxel), g_voxel), di, at);  // 3 floats each
  VF g[3][8];
  QuadCorners<kGradientStride, 3>(df, m.bricks.gradients(), at, g);
  VF gq[3];
  for (int c = 0; c < 3; ++c) gq[c] = Trilinear(g[c], frac_v[0], frac_v[1], frac_v[2]);
  Shade(df, shade_constants, gq, dir, hn::RebindMask(df, need), rgb);
}

// One packet of kL rays: the one-ray march's operations on every lane (ray_march.cpp).
// The march stays one loop on purpose: the lanes' accumulators, current cells and bricks live
// in vector registers from sample to sample; its steps that need no such state are the
// HWY_INLINE helpers above.
template <int kVpv, bool kShade>
void RenderPacket(MarchContext& m, const PacketRect& r) {
  const DF df;
  const DI di;
  const DD dd;
  const DU8 du8;
  PacketLanes<kL> p;
  {
    SampleRange range[kL];
    SampleRanges(m, p, PrepareLanes(m, &p, r), range);
    if (!StartLanes(&p, range)) return MarchRaysOfPacket<kL>(m, r);
  }
  const float* values = m.bricks.values();
  const BakedTransferFunction::View& table = m.table;
  const bool track = !m.visible.empty();
  VD top_d[3];
  VI cur[3];  // per axis, the lanes' current cells (−1: none)
  for (int a = 0; a < 3; ++a) {
    top_d[a] = hn::Set(dd, m.top[a]);
    cur[a] = hn::Set(di, -1);
  }
  VF acc_r = hn::Zero(df), acc_g = acc_r, acc_b = acc_r, acc_a = acc_r;
  const VF one = hn::Set(df, 1.0f), ert_v = hn::Set(df, m.ert);
  const VF vmin_v = hn::Set(df, table.vmin_f), inv_v = hn::Set(df, table.inv_width);
  const VF entries_f = hn::Set(df, table.entries_f);
  const VI entries_max = hn::Set(di, table.entries - 1),
           below_clear = hn::Set(di, m.clear_entries - 1);
  const VI three = hn::Set(di, 3), low_byte = hn::Set(di, 0xFF);
  const auto parts_read = hn::LoadDup128(du8, kPartsReadTable);
  VF dir[3];
  for (int a = 0; a < 3; ++a) dir[a] = hn::Load(df, p.dir[a]);
  const ShadeConstants shade_constants(df, m);
  VI parts_v = hn::Load(di, p.parts), brick_v = hn::Load(di, p.brick);
  VI next_v = hn::Load(di, p.next), last_v = hn::Load(di, p.last);
  HWY_ALIGN int32_t base[3][kL];
  HWY_ALIGN int32_t at[kL];
  for (;;) {
    // Lanes with next ≤ k ≤ last take sample k.
    const VI k_v = hn::Set(di, p.k);
    const auto in_range = hn::Not(hn::Or(hn::Gt(k_v, last_v), hn::Gt(next_v, k_v)));
    p.act = Bits(di, in_range);
    if (!p.act) {
      p.lazy = 0;
      if (!ResumeLanes(&p)) break;
      continue;
    }
    VI base_v[3];
    VF frac_v[3];
    SampleCoordinates(p, top_d, base_v, frac_v);
    auto act_mask = in_range;  // p.act as a mask
    if (p.lazy) {              // the lazy lanes still inside their regions skip on
      auto inside = hn::And(MaskOf(di, p.lazy), in_range);
      for (int a = 0; a < 3; ++a)  // the regions from memory: registers are scarce here
        inside = hn::And(inside, hn::And(hn::Not(hn::Lt(base_v[a], hn::Load(di, p.skip_lo[a]))),
                                         hn::Lt(base_v[a], hn::Load(di, p.skip_hi[a]))));
      p.lazy = Bits(di, inside);
      p.act &= ~p.lazy;
      act_mask = hn::AndNot(inside, act_mask);
    }
    const auto same = hn::And(hn::And(hn::Eq(hn::ShiftRight<2>(base_v[0]), cur[0]),
                                      hn::Eq(hn::ShiftRight<2>(base_v[1]), cur[1])),
                              hn::Eq(hn::ShiftRight<2>(base_v[2]), cur[2]));
    bool stored_base = false;
    if (const unsigned changed = ~Bits(di, same) & p.act) {
      for (int a = 0; a < 3; ++a) hn::Store(base_v[a], di, base[a]);
      stored_base = true;
      const unsigned entered = EnterCells<kL, kShade>(m, &p, changed, base);
      if (entered != changed) act_mask = MaskOf(di, p.act);  // lanes that started a skip
      const auto em = MaskOf(di, entered);
      for (int a = 0; a < 3; ++a) cur[a] = hn::IfThenElse(em, hn::ShiftRight<2>(base_v[a]), cur[a]);
      brick_v = hn::Load(di, p.brick);
      parts_v = hn::Load(di, p.parts);
    }
    if (!p.act) {  // every lane in range skips: their skips end, on to the next sample taken
      EndSkips(m, &p);
      next_v = hn::Load(di, p.next);
      if (!ResumeLanes(&p)) break;
      continue;
    }
    p.skipped += static_cast<uint64_t>(std::popcount(p.lazy));  // they skip sample k
    p.samples += static_cast<uint64_t>(std::popcount(p.act));
    const auto taking_i = act_mask;
    const VI ox = hn::And(base_v[0], three), oy = hn::And(base_v[1], three),
             oz = hn::And(base_v[2], three);
    if (kVpv == 1 && (p.act & ~p.whole)) {
      // Lanes with a brick that misses parts: the parts each reads (kPartsRead of its pattern,
      // by a byte shuffle) against those it holds.
      const VI pattern = hn::Or(hn::IfThenElseZero(hn::Eq(ox, three), hn::Set(di, 1)),
                                hn::Or(hn::IfThenElseZero(hn::Eq(oy, three), hn::Set(di, 2)),
                                       hn::IfThenElseZero(hn::Eq(oz, three), hn::Set(di, 4))));
      const VI reads = hn::BitCast(di, hn::TableLookupBytes(parts_read, hn::BitCast(du8, pattern)));
      const VI missing = hn::And(hn::AndNot(parts_v, reads), low_byte);
      if (const unsigned lanes = Bits(di, hn::And(taking_i, hn::Ne(missing, hn::Zero(di))))) {
        if (!stored_base)
          for (int a = 0; a < 3; ++a) hn::Store(base_v[a], di, base[a]);
        stored_base = true;
        FillLaneParts(m, &p, lanes, base);
        parts_v = hn::Load(di, p.parts);
      }
    }
    // Each lane's base voxel: brick + (bx & 3) + 5·((by & 3) + 5·(bz & 3)).
    const VI yz = hn::Add(oy, hn::Add(hn::ShiftLeft<2>(oz), oz));
    const VI voxel = hn::Add(brick_v, hn::Add(ox, hn::Add(hn::ShiftLeft<2>(yz), yz)));
    hn::Store(kVpv == 4 ? hn::ShiftLeft<2>(voxel) : voxel, di, at);
    VF cr, cg, cb, value;
    VF quad[4][8];
    if constexpr (kVpv == 1) {
      VF c[8];
      ScalarCorners(df, values, at, c);
      value = Trilinear(c, frac_v[0], frac_v[1], frac_v[2]);
    } else {
      QuadCorners<4, 4>(df, values, at, quad);
      value = Trilinear(quad[3], frac_v[0], frac_v[1], frac_v[2]);
    }
    // The table's Position and entry (BakedTransferFunction::View), lane by lane the same.
    VF pos = hn::Mul(hn::Sub(value, vmin_v), inv_v);
    pos = hn::IfThenElseZero(hn::Ge(pos, hn::Zero(df)), pos);  // !(p >= 0) → 0, NaN too
    pos = hn::Min(entries_f, pos);
    const VI idx = hn::Min(hn::ConvertTo(di, pos), entries_max);
    // Every lane taking the sample at an entry below clear_entries: α = 0 exactly, so the
    // composite would leave every sum as it is.
    if (!(Bits(di, hn::Gt(idx, below_clear)) & p.act)) {
      ++p.k;
      continue;
    }
    hn::Store(hn::ShiftLeft<3>(idx), di, at);  // RgbaStep records of 8 floats
    VF rgba[4];
    TableRgba(df, table.steps, at, hn::Sub(pos, hn::ConvertTo(df, idx)), rgba);
    cr = rgba[0];
    cg = rgba[1];
    cb = rgba[2];
    const VF ca = rgba[3];
    if constexpr (kVpv == 4) {
      const VF inv255 = hn::Set(df, 1.0f / 255.0f);
      cr = hn::Mul(Trilinear(quad[0], frac_v[0], frac_v[1], frac_v[2]), inv255);
      cg = hn::Mul(Trilinear(quad[1], frac_v[0], frac_v[1], frac_v[2]), inv255);
      cb = hn::Mul(Trilinear(quad[2], frac_v[0], frac_v[1], frac_v[2]), inv255);
    }
    const auto taking = hn::RebindMask(df, taking_i);
    if (kShade || track) {
      if (const unsigned seen = Bits(df, hn::And(taking, hn::Gt(ca, hn::Zero(df))))) {
        if (!stored_base)
          for (int a = 0; a < 3; ++a) hn::Store(base_v[a], di, base[a]);
        if (track) MarkLanesVisible(m, seen, base);
        if constexpr (kShade) {
          if (const unsigned missing = seen & ~p.gradients) FillLaneGradients(m, &p, missing, base);
          VF rgb[3] = {cr, cg, cb};
          ShadeLanes(m, shade_constants, dir, seen, voxel, brick_v, frac_v, at, rgb);
          cr = rgb[0];
          cg = rgb[1];
          cb = rgb[2];
        }
      }
    }
    // Composite (w = 0 on idle lanes leaves their sums as they are).
    const VF w = hn::IfThenElseZero(taking, hn::Mul(hn::Sub(one, acc_a), ca));
    acc_r = hn::Add(acc_r, hn::Mul(w, cr));
    acc_g = hn::Add(acc_g, hn::Mul(w, cg));
    acc_b = hn::Add(acc_b, hn::Mul(w, cb));
    acc_a = hn::Add(acc_a, w);
    if (const unsigned stop = Bits(df, hn::And(taking, hn::Ge(acc_a, ert_v)))) {
      StopLanes(m, &p, stop);
      last_v = hn::Load(di, p.last);
    }
    ++p.k;
  }
  HWY_ALIGN float sums[4][kL];
  hn::Store(acc_r, df, sums[0]);
  hn::Store(acc_g, df, sums[1]);
  hn::Store(acc_b, df, sums[2]);
  hn::Store(acc_a, df, sums[3]);
  FinishLanes(m, p, sums, r);
}

}  // namespace

PacketKernel KernelFor(int values_per_voxel, bool shade) {
  PacketKernel k;
  k.lanes = kL;
  k.pixels_high = kL >= 16 ? 4 : 2;  // compact packets: their rays stay together
  k.pixels_wide = kL / k.pixels_high;
  if (values_per_voxel == 1)
    k.render = shade ? &RenderPacket<1, true> : &RenderPacket<1, false>;
  else
    k.render = shade ? &RenderPacket<4, true> : &RenderPacket<4, false>;
  k.target = hwy::TargetName(HWY_TARGET);
  return k;
}

}  // namespace HWY_NAMESPACE
}  // namespace zc::render
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace zc::render {

HWY_EXPORT(KernelFor);

PacketKernel ChoosePacketKernel(int values_per_voxel, bool shade) {
  return HWY_DYNAMIC_DISPATCH(KernelFor)(values_per_voxel, shade);
}

std::vector<int64_t> PacketKernelTargets() {
  return hwy::SupportedAndGeneratedTargets();
}

const char* PacketKernelTargetName(int64_t target) {
  return hwy::TargetName(target);
}

ScopedPacketTargetForTesting::ScopedPacketTargetForTesting(int64_t target) {
  hwy::SetSupportedTargetsForTest(target);
}
ScopedPacketTargetForTesting::~ScopedPacketTargetForTesting() {
  hwy::SetSupportedTargetsForTest(0);
}

}  // namespace zc::render
#endif  // HWY_ONCE
