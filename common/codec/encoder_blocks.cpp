// The block record writer, a block's quantization and plain Haar details, and the assembly of
// the records into payload and block table: the per-block steps every phase encoder shares
// (encoder_blocks.h).
#include "common/codec/encoder_blocks.h"

#include "common/codec/bits.h"
#include "common/codec/block_record.h"
#include "common/codec/haar.h"
#include "common/codec/positions.h"
#include "common/util/check.h"

namespace zc::codec::detail {
namespace {

void AppendU64(std::vector<uint8_t>& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

}  // namespace

EncodedBlock WriteBlock(const BlockCodes& bk, int channels) {
  EncodedBlock out;
  int n2[kCellsPerBlock], n1[kCellsPerBlock];
  int64_t max2 = 0, max1 = 0;
  int64_t avg_lo[3], avg_hi[3];
  for (int ch = 0; ch < channels; ++ch) {
    avg_lo[ch] = INT64_MAX;
    avg_hi[ch] = INT64_MIN;
  }
  for (int c = 0; c < kCellsPerBlock; ++c) {
    const uint64_t m = bk.significant[c];
    for (uint64_t r = m; r; r &= r - 1) {
      const int p = std::countr_zero(r);
      for (int ch = 0; ch < channels; ++ch) {
        const int64_t a = std::abs(static_cast<int64_t>(bk.code[ch][c][p]));
        (p < kLevel2Details ? max2 : max1) = std::max(p < kLevel2Details ? max2 : max1, a);
      }
    }
    n2[c] = std::popcount(m & 127);
    n1[c] = std::popcount(m >> kLevel2Details);
    if (m) out.nonnull |= 1ull << c;
    out.kept += static_cast<uint64_t>(n2[c] + n1[c]);
    for (int ch = 0; ch < channels; ++ch) {
      avg_lo[ch] = std::min<int64_t>(avg_lo[ch], bk.average[c][ch]);
      avg_hi[ch] = std::max<int64_t>(avg_hi[ch], bk.average[c][ch]);
    }
  }
  const int w2 = SignedWidth(max2), w1 = SignedWidth(max1);
  int avg_width = 0;
  for (int ch = 0; ch < channels; ++ch)
    avg_width = std::max(avg_width, UnsignedWidth(static_cast<uint64_t>(avg_hi[ch] - avg_lo[ch])));
  ZC_CHECK(w2 <= 31 && w1 <= 31 && avg_width <= 31);
  // Segment sizes and the directory.
  uint64_t segment_bits[kSupercells] = {};
  for (int c = 0; c < kCellsPerBlock; ++c) {
    uint64_t& seg = segment_bits[c >> 3];
    if ((c & 7) == 0) seg += static_cast<uint64_t>(8 * channels * avg_width);
    if (bk.significant[c])
      seg += kCellHeaderBits + static_cast<uint64_t>(RecordBits(n2[c], n1[c], channels, w2, w1));
  }
  uint64_t dir[kSupercells] = {0};
  for (int s = 1; s < kSupercells; ++s) dir[s] = dir[s - 1] + segment_bits[s - 1];
  const int dir_width = UnsignedWidth(dir[7]);
  ZC_CHECK(dir_width <= 31);

  BitWriter w;
  for (int ch = 0; ch < channels; ++ch) w.PutSigned(avg_lo[ch], kBaseBits);
  w.Put(static_cast<uint64_t>(avg_width), kWidthBits);
  w.Put(static_cast<uint64_t>(w2), kWidthBits);
  w.Put(static_cast<uint64_t>(w1), kWidthBits);
  w.Put(static_cast<uint64_t>(dir_width), kWidthBits);
  for (int s = 1; s < kSupercells; ++s) w.Put(dir[s], dir_width);
  for (int s = 0; s < kSupercells; ++s) {
    const int first = 8 * s;
    for (int c = first; c < first + 8; ++c)
      for (int ch = 0; ch < channels; ++ch)
        w.Put(static_cast<uint64_t>(bk.average[c][ch] - avg_lo[ch]), avg_width);
    for (int c = first; c < first + 8; ++c)
      if (bk.significant[c]) w.Put(static_cast<uint64_t>(n2[c] | (n1[c] << 3)), kCellHeaderBits);
    for (int c = first; c < first + 8; ++c) {
      const uint64_t m = bk.significant[c];
      if (!m) continue;
      const uint64_t m2 = m & 127, m1 = m >> kLevel2Details;
      w.Put(RankOf(m2), Level2PositionBits(n2[c]));
      w.Put(RankOf(m1), Level1PositionBits(n1[c]));
      for (uint64_t r = m2; r; r &= r - 1)
        for (int ch = 0; ch < channels; ++ch) w.PutSigned(bk.code[ch][c][std::countr_zero(r)], w2);
      for (uint64_t r = m1; r; r &= r - 1)
        for (int ch = 0; ch < channels; ++ch)
          w.PutSigned(bk.code[ch][c][kLevel2Details + std::countr_zero(r)], w1);
    }
  }
  out.bytes = w.Finish();
  return out;
}

void QuantizeBlock(const BlockDetails& bd, int channels, const Quantizer& q, BlockCodes* bk) {
  for (int c = 0; c < kCellsPerBlock; ++c) {
    uint64_t m = 0;
    for (int p = 0; p < kDetailsPerCell; ++p) {
      if (!q.Keeps(bd, channels, c, p)) {
        for (int ch = 0; ch < channels; ++ch) bk->code[ch][c][p] = 0;
        continue;
      }
      m |= 1ull << p;
      for (int ch = 0; ch < channels; ++ch)
        bk->code[ch][c][p] = Quantize(bd.d[ch][c][p], q.Step(p));
    }
    bk->significant[c] = m;
  }
}

void PlainDetails(const BlockSamples& s, int channels, BlockDetails* bd, int64_t* cell_sums) {
  for (int ch = 0; ch < channels; ++ch)
    for (int c = 0; c < kCellsPerBlock; ++c) {
      int64_t t[8];
      for (int g = 0; g < 8; ++g) {
        int64_t v[8];
        for (int e = 0; e < 8; ++e) v[e] = s.At(ch, c, CellVoxelIndex(g, e));
        Hadamard8(v);
        t[g] = v[0];
        for (int k = 1; k < 8; ++k)
          bd->d[ch][c][kLevel2Details + 7 * g + k - 1] = static_cast<double>(v[k]);
      }
      Hadamard8(t);
      for (int k = 1; k < 8; ++k) bd->d[ch][c][k - 1] = static_cast<double>(t[k]);
      cell_sums[c * 3 + ch] = t[0];
    }
}

void Assemble(std::vector<EncodedBlock>& encoded, EncodedVolume* out) {
  uint64_t total = 0, kept = 0;
  for (const auto& e : encoded) total += e.bytes.size();
  out->payload.reserve(total + 8);
  out->block_table.reserve(encoded.size() * kBlockEntryBytes);
  for (auto& e : encoded) {
    AppendU64(out->block_table, out->payload.size());
    AppendU64(out->block_table, e.nonnull);
    out->payload.insert(out->payload.end(), e.bytes.begin(), e.bytes.end());
    kept += e.kept;
    std::vector<uint8_t>().swap(e.bytes);
  }
  out->payload.resize(out->payload.size() + 8, 0);
  out->info.details_kept = kept;
}

}  // namespace zc::codec::detail
