// Opening a .zcv's sections (block table, octree), locating and parsing cell records, and
// decoding files without prediction; predicted_decode.cpp decodes lossy cells.
#include "common/codec/compressed_volume.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <type_traits>

#include "common/codec/bits.h"
#include "common/codec/block_record.h"
#include "common/codec/haar.h"
#include "common/codec/haar_inverse.h"
#include "common/codec/lifting.h"
#include "common/codec/positions.h"
#include "common/util/check.h"

namespace zc::codec {
namespace {

// Coefficients decoded from a corrupt file are clamped so integer arithmetic never overflows;
// valid files stay far inside (|sums| < 2^22 for 16-bit data).
constexpr int64_t kCoefficientLimit = int64_t{1} << 26;

inline int32_t ClampCoefficient(int64_t v) {
  return static_cast<int32_t>(std::clamp(v, -kCoefficientLimit, kCoefficientLimit));
}

inline uint64_t LoadU64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap64(v);
  return v;
}
inline int32_t LoadI32(const uint8_t* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  if constexpr (std::endian::native == std::endian::big) v = __builtin_bswap32(v);
  return static_cast<int32_t>(v);
}

// Sign (−1)^popcount(k & e) as ±1.
constexpr int Sign(int k, int e) {
  return (std::popcount(static_cast<unsigned>(k & e)) & 1) ? -1 : 1;
}

}  // namespace

CompressedVolume::CompressedVolume(VolumeInfo info, std::span<const uint8_t> block_table,
                                   std::span<const uint8_t> octree,
                                   std::span<const uint8_t> payload, std::string source)
    : info_(std::move(info)), source_(std::move(source)), payload_(payload) {
  block_counts_ = info_.BlockCounts();
  ParseBlocks(block_table);
  if (!octree.empty()) ParseOctree(octree);
  if (predicted()) BuildAverages();
}

void CompressedVolume::ParseBlocks(std::span<const uint8_t> table) {
  const int64_t n = info_.BlockCount();
  auto fail = [&](const std::string& section, int64_t block, const std::string& what) {
    throw Error(source_ + ": corrupt " + section + " section: block " + std::to_string(block) +
                ": " + what);
  };
  if (table.size() != static_cast<size_t>(n) * kBlockEntryBytes)
    throw Error(source_ + ": corrupt block table section: " + std::to_string(table.size()) +
                " bytes, expected " + std::to_string(n * kBlockEntryBytes));
  if (payload_.size() < 8)
    throw Error(source_ + ": corrupt payload section: shorter than its 8-byte padding");
  const uint64_t limit = (payload_.size() - 8) * 8;  // bits usable before the padding
  const int channels = info_.channels;
  const uint8_t* p = payload_.data();
  blocks_.resize(n);
  for (int64_t bi = 0; bi < n; ++bi) {
    BlockLayout& b = blocks_[bi];
    const uint64_t offset = LoadU64(&table[bi * kBlockEntryBytes]);
    b.nonnull = LoadU64(&table[bi * kBlockEntryBytes + 8]);
    if (offset > payload_.size() - 8) fail("block table", bi, "payload offset out of range");
    uint64_t pos = offset * 8;
    if (pos + BlockHeaderBits(channels) > limit) fail("payload", bi, "record header truncated");
    for (int c = 0; c < channels; ++c) {
      b.base[c] = SignExtend(GetBits(p, pos, kBaseBits), kBaseBits);
      pos += kBaseBits;
    }
    b.avg_width = static_cast<uint8_t>(GetBits(p, pos, kWidthBits));
    b.w2 = static_cast<uint8_t>(GetBits(p, pos + 5, kWidthBits));
    b.w1 = static_cast<uint8_t>(GetBits(p, pos + 10, kWidthBits));
    b.dir_width = static_cast<uint8_t>(GetBits(p, pos + 15, kWidthBits));
    pos += 4 * kWidthBits;
    if (pos + 7ull * b.dir_width > limit) fail("payload", bi, "segment directory truncated");
    for (int s = 1; s < kSupercells; ++s)
      b.segment[s] = static_cast<uint32_t>(GetBits(p, pos + (s - 1) * b.dir_width, b.dir_width));
    pos += 7ull * b.dir_width;
    b.bit_base = pos;
    const uint64_t averages = 8ull * channels * b.avg_width;
    uint64_t run = 0;
    for (int s = 0; s < kSupercells; ++s) {
      if (run != b.segment[s])
        fail("payload", bi, "segment directory does not match segment sizes");
      const uint64_t nn = (b.nonnull >> (8 * s)) & 255;
      const uint64_t headers = b.bit_base + run + averages;
      const int count = std::popcount(nn);
      if (headers + static_cast<uint64_t>(count) * kCellHeaderBits > limit)
        fail("payload", bi, "cell headers run past the payload");
      run += averages + static_cast<uint64_t>(count) * kCellHeaderBits;
      for (int h = 0; h < count; ++h) {
        const uint64_t hdr = GetBits(p, headers + h * kCellHeaderBits, kCellHeaderBits);
        const int n2 = static_cast<int>(hdr & 7), n1 = static_cast<int>(hdr >> 3);
        if (n1 > kLevel1Details || n1 + n2 == 0) fail("payload", bi, "invalid cell header");
        run += static_cast<uint64_t>(RecordBits(n2, n1, channels, b.w2, b.w1));
      }
      if (b.bit_base + run > limit) fail("payload", bi, "cell records run past the payload");
      if (run > UINT32_MAX) fail("payload", bi, "record too large");
    }
  }
}

void CompressedVolume::ParseOctree(std::span<const uint8_t> octree) {
  const int64_t n = info_.BlockCount();
  if (octree.size() != static_cast<size_t>(n) * kOctreeEntryBytes)
    throw Error(source_ + ": corrupt octree section: " + std::to_string(octree.size()) +
                " bytes, expected " + std::to_string(n * kOctreeEntryBytes));
  octree_.resize(n);
  for (int64_t bi = 0; bi < n; ++bi) {
    const uint8_t* e = &octree[bi * kOctreeEntryBytes];
    OctreeLevels& o = octree_[bi];
    o.min = LoadI32(e);
    o.max = LoadI32(e + 4);
    if (o.min > o.max)
      throw Error(source_ + ": corrupt octree section: block " + std::to_string(bi) +
                  " has min > max");
    for (int sc = 0; sc < 8; ++sc) {
      const uint8_t code = e[8 + sc];
      o.supercells[sc] = {RangeCodeMin(o.min, o.max, code & 15, kSupercellCodeLevels),
                          RangeCodeMax(o.min, o.max, code >> 4, kSupercellCodeLevels)};
    }
    for (int c = 0; c < kCellsPerBlock; ++c)
      o.codes[c] = static_cast<uint8_t>((e[16 + c / 2] >> (4 * (c & 1))) & 15);
  }
}

namespace {

// Position-field sizes by count, so locating a record takes no data-dependent branches.
constexpr auto kL2PositionBits = [] {
  std::array<uint8_t, 8> t{};
  for (int n = 0; n < 8; ++n) t[n] = static_cast<uint8_t>(Level2PositionBits(n));
  return t;
}();
constexpr auto kL1PositionBits = [] {
  std::array<uint8_t, 64> t{};
  for (int n = 0; n < 64; ++n) t[n] = static_cast<uint8_t>(Level1PositionBits(n));
  return t;
}();
// The level-2 position sets by count and rank, for every rank a field can hold (damaged ones
// too: SetOfRank's answer): a lookup where the search is a chain of dependent loads.
const auto kLevel2Sets = [] {
  std::array<std::array<uint8_t, 64>, 8> t{};
  for (int n = 0; n < 8; ++n)
    for (uint64_t r = 0; r < 64; ++r)
      t[n][r] = static_cast<uint8_t>(SetOfRank(r, kLevel2Details, n));
  return t;
}();
static_assert(RankBits(kLevel2Details, 3) <= 6, "level-2 ranks index 64 entries");
// Level-1 position q (0..55) of band k = q % 7 + 1 and group g = q / 7 → its slot 8k + g in a
// cell's dense coefficients; 56..63 (corrupt) → the scratch slot 64.
constexpr auto kL1Slot = [] {
  std::array<uint8_t, 64> t{};
  for (int q = 0; q < 64; ++q) t[q] = static_cast<uint8_t>(q < 56 ? 8 * (q % 7 + 1) + q / 7 : 64);
  return t;
}();

// Position-field bits of a record by its 9-bit cell header (n2 in bits 0..2, n1 above).
constexpr auto kHeaderPositionBits = [] {
  std::array<uint8_t, 512> t{};
  for (int h = 0; h < 512; ++h)
    t[h] = static_cast<uint8_t>(kL2PositionBits[h & 7] + kL1PositionBits[h >> 3]);
  return t;
}();

// A w-bit two's-complement field (1 ≤ w ≤ 57) at bit `pos`.
inline int64_t SignedField(const uint8_t* p, uint64_t pos, int w) {
  uint64_t word;
  std::memcpy(&word, p + (pos >> 3), 8);
  if constexpr (std::endian::native == std::endian::big) word = __builtin_bswap64(word);
  return static_cast<int64_t>(word << (64 - w - static_cast<int>(pos & 7))) >> (64 - w);
}

}  // namespace

void CompressedVolume::LocateRecord(const BlockLayout& b, int cell, uint64_t* record_bit, int* n2,
                                    int* n1) const {
  const uint8_t* p = payload_.data();
  const int s = cell >> 3, l = cell & 7;
  const int channels = info_.channels;
  const uint64_t nn = (b.nonnull >> (8 * s)) & 255;
  uint64_t hpos = b.bit_base + b.segment[s] + 8ull * channels * b.avg_width;
  uint64_t rec = hpos + static_cast<uint64_t>(std::popcount(nn)) * kCellHeaderBits;
  const int before = std::popcount(nn & ((1u << l) - 1));
  // The records before this cell's: their position fields by table, their codes by the sums
  // of their counts; six 9-bit headers per read.
  uint64_t position_bits = 0, sum_n2 = 0, sum_n1 = 0;
  for (int q = 0; q < before; q += 6) {
    uint64_t w = GetBits(p, hpos + static_cast<uint64_t>(q) * kCellHeaderBits, 6 * kCellHeaderBits);
    for (int i = q; i < std::min(before, q + 6); ++i, w >>= kCellHeaderBits) {
      const unsigned h = static_cast<unsigned>(w & 511);
      position_bits += kHeaderPositionBits[h];
      sum_n2 += h & 7;
      sum_n1 += h >> 3;
    }
  }
  rec += position_bits + static_cast<uint64_t>(channels) * (sum_n2 * b.w2 + sum_n1 * b.w1);
  hpos += static_cast<uint64_t>(before) * kCellHeaderBits;
  const uint64_t hdr = GetBits(p, hpos, kCellHeaderBits);
  *n2 = static_cast<int>(hdr & 7);
  *n1 = static_cast<int>(hdr >> 3);
  *record_bit = rec;
}

int32_t CompressedVolume::Average(const BlockLayout& b, int cell, int channel) const {
  const uint64_t pos = b.bit_base + b.segment[cell >> 3] +
                       static_cast<uint64_t>((cell & 7) * info_.channels + channel) * b.avg_width;
  const int64_t a =
      static_cast<int64_t>(GetBits(payload_.data(), pos, b.avg_width)) + b.base[channel];
  return ClampCoefficient(a * (int64_t{1} << info_.average_shift));
}

template <int C>
void CompressedVolume::ParseCell(const BlockLayout& b, int cell, int32_t (*t)[8],
                                 int32_t (*d)[kDenseSlots], bool level1) const {
  for (int ch = 0; ch < C; ++ch) t[ch][0] = Average(b, cell, ch);
  const uint8_t* p = payload_.data();
  uint64_t pos;
  int n2, n1;
  LocateRecord(b, cell, &pos, &n2, &n1);
  n1 = std::min(n1, kLevel1Details);  // validated on open
  // Positions are ranks (positions.h): any rank, even a damaged one, names n distinct positions.
  const uint64_t m2 = kLevel2Sets[n2][GetBits(p, pos, kL2PositionBits[n2])];
  pos += kL2PositionBits[n2];
  const uint64_t l1_rank = GetBits(p, pos, kL1PositionBits[n1]);
  pos += kL1PositionBits[n1];
  const int64_t step2 = info_.step_level2, step1 = info_.step_level1;
  const int w2 = b.w2, w1 = b.w1;
  // Codes of width 0 are all 0 and take no bits: nothing to add (t and d start at 0).
  if (w2 > 0) {
    for (uint64_t m = m2; m; m &= m - 1) {
      const int k = std::countr_zero(m) + 1;
      for (int ch = 0; ch < C; ++ch, pos += w2)
        t[ch][k] += ClampCoefficient(SignedField(p, pos, w2) * step2);
    }
  }
  if (!level1 || w1 == 0) return;
  for (uint64_t m = SetOfRank(l1_rank, kLevel1Details, n1); m; m &= m - 1) {
    const int slot = kL1Slot[std::countr_zero(m)];
    for (int ch = 0; ch < C; ++ch, pos += w1)
      d[ch][slot] += ClampCoefficient(SignedField(p, pos, w1) * step1);
  }
}

int32_t CompressedVolume::NullCellValue(int64_t block, int cell, int channel) const {
  return std::clamp(RoundDiv8(RoundDiv8(Average(blocks_[block], cell, channel))),
                    info_.sample_min[channel], info_.sample_max[channel]);
}

void CompressedVolume::DecodeUnpredicted(int64_t block, int cell, int32_t* out) const {
  const BlockLayout& b = blocks_[block];
  const int channels = info_.channels;
  if (!((b.nonnull >> cell) & 1)) {
    for (int ch = 0; ch < channels; ++ch)
      std::fill(out + ch * 64, out + ch * 64 + 64, NullCellValue(block, cell, ch));
    return;
  }
  alignas(32) int32_t t[3][8] = {};
  alignas(32) int32_t d[3][kDenseSlots] = {};
  if (channels == 1)
    ParseCell<1>(b, cell, t, d);
  else
    ParseCell<3>(b, cell, t, d);
  for (int ch = 0; ch < channels; ++ch)
    InverseCell(t[ch], d[ch], info_.sample_min[ch], info_.sample_max[ch], out + ch * 64);
}

template void CompressedVolume::ParseCell<1>(const BlockLayout&, int, int32_t (*)[8],
                                             int32_t (*)[kDenseSlots], bool) const;
template void CompressedVolume::ParseCell<3>(const BlockLayout&, int, int32_t (*)[8],
                                             int32_t (*)[kDenseSlots], bool) const;

void CompressedVolume::ToValues(const int32_t* v, float* out) const {
  if (!info_.IsRgb()) {
    for (int i = 0; i < 64; ++i) out[i] = static_cast<float>(v[i]);
    return;
  }
  for (int i = 0; i < 64; ++i) {
    int32_t r, g, bl;
    YCoCgToRgb(v[i], v[64 + i], v[128 + i], &r, &g, &bl);
    out[4 * i] = static_cast<float>(r);
    out[4 * i + 1] = static_cast<float>(g);
    out[4 * i + 2] = static_cast<float>(bl);
    out[4 * i + 3] = static_cast<float>(r + 2 * g + bl);
  }
}

void CompressedVolume::DecodeCellValues(int64_t block, int cell, float* out) const {
  if (!info_.IsRgb() && !predicted()) {
    const BlockLayout& b = blocks_[block];
    if (!((b.nonnull >> cell) & 1)) {
      std::fill(out, out + 64, static_cast<float>(NullCellValue(block, cell)));
      return;
    }
    alignas(32) int32_t t[1][8] = {};
    alignas(32) int32_t d[1][kDenseSlots] = {};
    ParseCell<1>(b, cell, t, d);
    InverseCellToFloat(t[0], d[0], info_.sample_min[0], info_.sample_max[0], out);
    return;
  }
  int32_t v[3 * 64];
  DecodeCell(block, cell, v);
  ToValues(v, out);
}

int32_t CompressedVolume::DecodeVoxel(int64_t i, int64_t j, int64_t k, int channel) const {
  const int64_t block = BlockIndex(i >> 4, j >> 4, k >> 4);
  const int li = static_cast<int>(i & 15), lj = static_cast<int>(j & 15),
            lk = static_cast<int>(k & 15);
  const int cell = CellIndex(li >> 2, lj >> 2, lk >> 2);
  if (predicted()) {
    // A lossy voxel depends on its group's neighbourhood: decode its cell.
    int32_t values[3 * 64];
    DecodeCell(block, cell, values);
    return values[64 * channel + (li & 3) + 4 * (lj & 3) + 16 * (lk & 3)];
  }
  const BlockLayout& b = blocks_[block];
  const int g = ((li >> 1) & 1) + 2 * ((lj >> 1) & 1) + 4 * ((lk >> 1) & 1);
  const int e = (li & 1) + 2 * (lj & 1) + 4 * (lk & 1);
  const int32_t lo = info_.sample_min[channel], hi = info_.sample_max[channel];
  // The segment usually spans two cache lines: ask for the second while the first arrives.
  __builtin_prefetch(payload_.data() + ((b.bit_base + b.segment[cell >> 3]) >> 3) + 64);
  const int32_t avg = Average(b, cell, channel);
  if (!((b.nonnull >> cell) & 1)) return std::clamp(RoundDiv8(RoundDiv8(avg)), lo, hi);

  const uint8_t* p = payload_.data();
  const int channels = info_.channels;
  uint64_t pos;
  int n2, n1;
  LocateRecord(b, cell, &pos, &n2, &n1);
  n1 = std::min(n1, kLevel1Details);
  const uint64_t m2 = kLevel2Sets[n2][GetBits(p, pos, kL2PositionBits[n2])];
  pos += kL2PositionBits[n2];
  const uint64_t m1 = SetOfRank(GetBits(p, pos, kL1PositionBits[n1]), kLevel1Details, n1);
  pos += kL1PositionBits[n1];
  const uint64_t l2_codes = pos;
  const uint64_t l1_codes = pos + static_cast<uint64_t>(n2) * channels * b.w2;
  const int64_t step2 = info_.step_level2, step1 = info_.step_level1;
  // Level 2: S0 of group g = Σ_k sign(k, g) T_k / 8.
  int64_t s0 = avg;
  int idx = 0;
  for (uint64_t m = m2; m; m &= m - 1, ++idx) {
    const int32_t code = SignExtend(
        GetBits(p, l2_codes + static_cast<uint64_t>(idx * channels + channel) * b.w2, b.w2), b.w2);
    s0 += Sign(std::countr_zero(m) + 1, g) * static_cast<int64_t>(ClampCoefficient(code * step2));
  }
  int64_t sum = RoundDiv8(static_cast<int32_t>(s0));
  // Level 1: the 7 details of group g, after the positions of the groups before it.
  idx = std::popcount(m1 & ((uint64_t{1} << (7 * g)) - 1));
  for (uint64_t gm = (m1 >> (7 * g)) & 127; gm; gm &= gm - 1, ++idx) {
    const int32_t code = SignExtend(
        GetBits(p, l1_codes + static_cast<uint64_t>(idx * channels + channel) * b.w1, b.w1), b.w1);
    sum += Sign(std::countr_zero(gm) + 1, e) * static_cast<int64_t>(ClampCoefficient(code * step1));
  }
  return std::clamp(RoundDiv8(static_cast<int32_t>(sum)), lo, hi);
}

CompressedVolume::PartSizes CompressedVolume::MeasureParts() const {
  PartSizes out;
  out.block_table = blocks_.size() * kBlockEntryBytes;
  out.octree = octree_.size() * kOctreeEntryBytes;
  out.payload = payload_.size();
  const int channels = info_.channels;
  for (const BlockLayout& b : blocks_) {
    out.block_headers_bits += static_cast<uint64_t>(BlockHeaderBits(channels));
    out.directory_bits += 7ull * b.dir_width;
    out.averages_bits += static_cast<uint64_t>(kCellsPerBlock) * channels * b.avg_width;
    out.cells += kCellsPerBlock;
    out.null_cells += static_cast<uint64_t>(kCellsPerBlock - std::popcount(b.nonnull));
    out.cell_headers_bits += static_cast<uint64_t>(std::popcount(b.nonnull)) * kCellHeaderBits;
    for (int c = 0; c < kCellsPerBlock; ++c) {
      if (!((b.nonnull >> c) & 1)) continue;
      uint64_t record;
      int n2, n1;
      LocateRecord(b, c, &record, &n2, &n1);
      out.positions_bits += static_cast<uint64_t>(Level2PositionBits(n2) + Level1PositionBits(n1));
      out.codes_bits +=
          static_cast<uint64_t>(channels) * static_cast<uint64_t>(n2 * b.w2 + n1 * b.w1);
    }
  }
  return out;
}

void RgbToYCoCg(int32_t r, int32_t g, int32_t b, int32_t* y, int32_t* co, int32_t* cg) {
  *co = r - b;
  const int32_t t = b + (*co >> 1);
  *cg = g - t;
  *y = t + (*cg >> 1);
}

void YCoCgToRgb(int32_t y, int32_t co, int32_t cg, int32_t* r, int32_t* g, int32_t* b) {
  const int32_t t = y - (cg >> 1);
  *g = std::clamp(cg + t, 0, 255);
  const int32_t bb = t - (co >> 1);
  *b = std::clamp(bb, 0, 255);
  *r = std::clamp(bb + co, 0, 255);
}

}  // namespace zc::codec
