#include "common/codec/encoder.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>

#include "common/codec/bits.h"
#include "common/codec/block_record.h"
#include "common/codec/compressed_volume.h"
#include "common/codec/haar.h"
#include "common/codec/lifting.h"
#include "common/util/check.h"
#include "common/util/parallel.h"

namespace zc::codec {
namespace {

using volume::Volume;
using volume::VoxelType;

constexpr int kBlockVoxels = kBlockEdge * kBlockEdge * kBlockEdge;
constexpr uint32_t kInfinityBits = 0x7f800000u;
const double kSqrt8 = std::sqrt(8.0);

// The volume as integer codec samples (format.h), gathered block by block.
class SampleSource {
 public:
  explicit SampleSource(const Volume& v) : v_(v), channels_(v.channels) {
    if (v.type == VoxelType::kF32) {
      float lo = std::numeric_limits<float>::infinity(), hi = -lo;
      const float* f = reinterpret_cast<const float*>(v.data.data());
      for (int64_t i = 0, n = v.VoxelCount() * v.channels; i < n; ++i) {
        lo = std::min(lo, f[i]);
        hi = std::max(hi, f[i]);
      }
      fmin_ = lo;
      fscale_ = hi > lo ? (static_cast<double>(hi) - lo) / kFixedPointMax : 1.0;
    }
  }

  int channels() const { return channels_; }
  double fixed_scale() const { return fscale_; }
  double fixed_offset() const { return fmin_; }

  // out[c * 4096 + x + 16y + 256z] for the block, the last voxel replicated past the edges.
  void GatherBlock(int64_t bx, int64_t by, int64_t bz, int32_t* out) const {
    const auto& d = v_.dims;
    for (int z = 0; z < kBlockEdge; ++z) {
      const int64_t k = std::min(bz * kBlockEdge + z, d[2] - 1);
      for (int y = 0; y < kBlockEdge; ++y) {
        const int64_t j = std::min(by * kBlockEdge + y, d[1] - 1);
        const int64_t row = d[0] * (j + d[1] * k);
        int32_t* o = out + kBlockEdge * (y + kBlockEdge * z);
        for (int x = 0; x < kBlockEdge; ++x) {
          const int64_t i = std::min(bx * kBlockEdge + x, d[0] - 1);
          Sample(row + i, o + x);
        }
      }
    }
  }

  // Codec samples of linear voxel `index`: out[c * 4096] for each channel.
  void Sample(int64_t index, int32_t* out) const {
    const uint8_t* p = v_.data.data();
    switch (v_.type) {
      case VoxelType::kU8:
        if (channels_ == 3) {
          const uint8_t* rgb = p + 3 * index;
          RgbToYCoCg(rgb[0], rgb[1], rgb[2], &out[0], &out[kBlockVoxels], &out[2 * kBlockVoxels]);
        } else {
          out[0] = p[index];
        }
        return;
      case VoxelType::kU16: {
        uint16_t u;
        std::memcpy(&u, p + 2 * index, 2);
        out[0] = u;
        return;
      }
      case VoxelType::kI16: {
        int16_t s;
        std::memcpy(&s, p + 2 * index, 2);
        out[0] = s;
        return;
      }
      case VoxelType::kF32: {
        float f;
        std::memcpy(&f, p + 4 * index, 4);
        out[0] = static_cast<int32_t>(std::lround((static_cast<double>(f) - fmin_) / fscale_));
        return;
      }
    }
  }

 private:
  const Volume& v_;
  int channels_;
  double fmin_ = 0.0, fscale_ = 1.0;
};

// Block and grid-cell coordinates.
struct BlockGrid {
  std::array<int64_t, 3> blocks{}, cells{};
  int64_t BlockCount() const { return blocks[0] * blocks[1] * blocks[2]; }
  std::array<int64_t, 3> BlockCoords(int64_t b) const {
    return {b % blocks[0], b / blocks[0] % blocks[1], b / blocks[0] / blocks[1]};
  }
  // Grid coordinates and key of cell c of block b.
  std::array<int64_t, 3> CellOf(int64_t b, int c) const {
    const auto bc = BlockCoords(b);
    const auto cc = CellCoords(c);
    return {4 * bc[0] + cc[0], 4 * bc[1] + cc[1], 4 * bc[2] + cc[2]};
  }
  int64_t Key(int64_t x, int64_t y, int64_t z) const { return x + cells[0] * (y + cells[1] * z); }
  int64_t Key(const std::array<int64_t, 3>& c) const { return Key(c[0], c[1], c[2]); }
  int64_t CellCount() const { return cells[0] * cells[1] * cells[2]; }
};

// A block's detail coefficients, per channel, cell and position p (0..6 level 2, 7 + 7g + k − 1
// level 1 of group g): sums of the samples (lossless) or of their residual (lossy), the scale
// of format.h either way.
struct BlockDetails {
  double d[3][kCellsPerBlock][kDetailsPerCell];
};

// Orthonormal magnitude of a detail position across channels, as float bits (monotonic).
inline uint32_t MagnitudeBits(const BlockDetails& bd, int channels, int c, int p) {
  const double norm = p < kLevel2Details ? 1.0 / 8.0 : 1.0 / kSqrt8;
  double m;
  if (channels == 1) {
    m = std::abs(bd.d[0][c][p]) * norm;
  } else {
    double sq = 0.0;
    for (int ch = 0; ch < channels; ++ch) sq += bd.d[ch][c][p] * bd.d[ch][c][p];
    m = std::sqrt(sq) * norm;
  }
  return std::bit_cast<uint32_t>(static_cast<float>(m));
}

// Round half away from zero to a multiple of `step`, as a code.
inline int32_t Quantize(double coefficient, int32_t step) {
  const double q = std::floor(std::abs(coefficient) / step + 0.5);
  const auto code = static_cast<int32_t>(std::min(q, double{1 << 28}));
  return coefficient < 0 ? -code : code;
}

// How details survive and are quantized.
struct Quantizer {
  bool lossless = false;
  uint32_t threshold_bits = kInfinityBits;  // keep magnitudes with bits > this
  int32_t step1 = 1, step2 = 1;
  int shift = 0;

  bool Keeps(const BlockDetails& bd, int channels, int c, int p) const {
    if (lossless) {
      for (int ch = 0; ch < channels; ++ch)
        if (bd.d[ch][c][p] != 0) return true;
      return false;
    }
    return MagnitudeBits(bd, channels, c, p) > threshold_bits;
  }
  int32_t Step(int p) const { return p < kLevel2Details ? step2 : step1; }
  // The stored form of a cell sum.
  int32_t StoredAverage(int64_t cell_sum) const {
    return static_cast<int32_t>(shift == 0 ? cell_sum
                                           : (cell_sum + (int64_t{1} << (shift - 1))) >> shift);
  }
  // Steps and the average shift for a threshold on orthonormal magnitudes.
  static Quantizer ForThreshold(uint32_t bits, double quant_factor) {
    Quantizer q;
    q.threshold_bits = bits;
    if (bits >= kInfinityBits) {
      q.shift = 6;
      return q;
    }
    const double step = std::bit_cast<float>(bits) * quant_factor;
    q.step2 = static_cast<int32_t>(std::max<int64_t>(1, std::llround(step * 8.0)));
    q.step1 = static_cast<int32_t>(std::max<int64_t>(1, std::llround(step * kSqrt8)));
    q.shift = std::clamp(static_cast<int>(std::floor(std::log2(std::max(1, q.step1)))), 0, 6);
    return q;
  }
};

// What a block record holds: stored averages, which details survive, their codes.
struct BlockCodes {
  int32_t average[kCellsPerBlock][3];
  uint64_t significant[kCellsPerBlock];  // bit p: position p survives
  int32_t code[3][kCellsPerBlock][kDetailsPerCell];
};

struct EncodedBlock {
  std::vector<uint8_t> bytes;
  uint64_t nonnull = 0;
  uint64_t kept = 0;
};

// The block record of block_record.h.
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

// Codes of one block from its details and the quantizer (averages filled by the caller).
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

// Per grid cell and channel: the sum of its 64 samples and of each group's 8 (lossy encoding).
struct CellSums {
  int channels = 1;
  std::vector<int32_t> cell;   // [key * channels + ch]
  std::vector<int32_t> group;  // [(key * channels + ch) * 8 + g]
};

// The samples of one block, x + 16y + 256z per channel.
struct BlockSamples {
  std::vector<int32_t> v = std::vector<int32_t>(3 * kBlockVoxels);
  int32_t At(int ch, int c, int e) const {
    // Voxel e of group g of cell c: CellVoxelIndex → block coordinates.
    const auto cc = CellCoords(c);
    const int q = e;  // cell-local voxel x + 4y + 16z
    const int x = 4 * cc[0] + (q & 3), y = 4 * cc[1] + ((q >> 2) & 3), z = 4 * cc[2] + (q >> 4);
    return v[static_cast<size_t>(ch * kBlockVoxels + x + kBlockEdge * (y + kBlockEdge * z))];
  }
};

CellSums SumCells(const SampleSource& source, const BlockGrid& grid, int threads) {
  CellSums sums;
  const int channels = source.channels();
  sums.channels = channels;
  sums.cell.assign(static_cast<size_t>(grid.CellCount() * channels), 0);
  sums.group.assign(static_cast<size_t>(grid.CellCount() * channels * 8), 0);
  std::vector<BlockSamples> scratch(threads);
  ParallelForWithThread(grid.BlockCount(), threads, [&](int64_t b, int thread) {
    const auto bc = grid.BlockCoords(b);
    BlockSamples& s = scratch[thread];
    source.GatherBlock(bc[0], bc[1], bc[2], s.v.data());
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const int64_t key = grid.Key(grid.CellOf(b, c));
      for (int ch = 0; ch < channels; ++ch) {
        int32_t total = 0;
        int32_t* g8 = &sums.group[static_cast<size_t>((key * channels + ch) * 8)];
        for (int q = 0; q < 64; ++q) {
          const int32_t v = s.At(ch, c, q);
          total += v;
          g8[((q >> 1) & 1) + 2 * ((q >> 3) & 1) + 4 * ((q >> 5) & 1)] += v;
        }
        sums.cell[static_cast<size_t>(key * channels + ch)] = total;
      }
    }
  });
  return sums;
}

// The smooth prediction's view of a volume while it is encoded: cell averages (the stored ones,
// or the exact sums while the threshold is searched) and decoded group averages of every grid
// cell. Its predictions are the decoder's, operation for operation (lifting.h).
class PredictionGrid {
 public:
  PredictionGrid(const BlockGrid& grid, int channels) : grid_(grid), channels_(channels) {}

  // Cell averages from cell sums stored with `shift` (0: exact).
  void SetAverages(const CellSums& sums, const Quantizer& q) {
    averages_.resize(sums.cell.size());
    for (size_t i = 0; i < averages_.size(); ++i)
      averages_[i] = CellAverageOf(q.StoredAverage(sums.cell[i]) * (int32_t{1} << q.shift));
  }
  // Groups: the exact group averages (while searching the threshold).
  void SetExactGroups(const CellSums& sums) {
    groups_.resize(sums.group.size());
    for (size_t i = 0; i < groups_.size(); ++i)
      groups_[i] = static_cast<float>(sums.group[i]) * 0.125f;
  }
  float* groups_of(int64_t key) { return &groups_[static_cast<size_t>(key * channels_ * 8)]; }
  void AllocateGroups() {
    groups_.assign(static_cast<size_t>(grid_.CellCount() * channels_ * 8), 0);
  }

  // The 27 cell averages around grid cell c for channel ch.
  void Averages27(const std::array<int64_t, 3>& c, int ch, float* out) const {
    for (int dz = -1, n = 0; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx, ++n) {
          const int64_t x = std::clamp<int64_t>(c[0] + dx, 0, grid_.cells[0] - 1),
                        y = std::clamp<int64_t>(c[1] + dy, 0, grid_.cells[1] - 1),
                        z = std::clamp<int64_t>(c[2] + dz, 0, grid_.cells[2] - 1);
          out[n] = averages_[static_cast<size_t>(grid_.Key(x, y, z) * channels_ + ch)];
        }
  }
  // Predicted voxels of grid cell c (64 per channel) from the current groups.
  void PredictedVoxels(const std::array<int64_t, 3>& c, float* out) const {
    alignas(32) float lattice[3 * 64];
    GatherLattice<4>(
        c.data(), grid_.cells.data(), channels_,
        [&](int64_t x, int64_t y, int64_t z) -> const float* {
          return &groups_[static_cast<size_t>(grid_.Key(x, y, z) * channels_ * 8)];
        },
        lattice);
    for (int ch = 0; ch < channels_; ++ch) PredictVoxels(lattice + 64 * ch, out + 64 * ch);
  }

 private:
  const BlockGrid& grid_;
  int channels_;
  std::vector<float> averages_;
  std::vector<float> groups_;
};

// Level-2 residual details of grid cell c (positions 0..6 of `details`, per channel): the Haar
// details of its group sums against 8 × the predicted group averages.
void LevelTwoResidual(const PredictionGrid& pg, const CellSums& sums, const BlockGrid& grid,
                      const std::array<int64_t, 3>& c, int ch, double* details) {
  float a27[27], predicted[8];
  pg.Averages27(c, ch, a27);
  PredictGroups(a27, predicted);
  const int32_t* s0 = &sums.group[static_cast<size_t>((grid.Key(c) * sums.channels + ch) * 8)];
  double r[8];
  for (int g = 0; g < 8; ++g) r[g] = static_cast<double>(s0[g]) - 8.0 * predicted[g];
  Hadamard8(r);
  for (int k = 1; k < 8; ++k) details[k - 1] = r[k];
}

// Level-1 residual details of cell c of a block (positions 7.., per channel) against the
// predicted voxels.
void LevelOneResidual(const BlockSamples& s, int c, int ch, const float* predicted,
                      double* details) {
  for (int g = 0; g < 8; ++g) {
    double r[8];
    for (int e = 0; e < 8; ++e) {
      const int q = CellVoxelIndex(g, e);
      r[e] = static_cast<double>(s.At(ch, c, q)) - predicted[q];
    }
    Hadamard8(r);
    for (int k = 1; k < 8; ++k) details[kLevel2Details + 7 * g + k - 1] = r[k];
  }
}

// Haar details of the samples themselves (lossless).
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

struct Histogram {
  std::vector<uint64_t> bins = std::vector<uint64_t>(65536, 0);
  uint64_t nonzero = 0;
};

// The magnitude (float bits) above which `wanted` details survive, from two histogram passes
// over every block's details (top 16 bits, then the low 16 bits of the boundary bin).
template <typename DetailsOf>
uint32_t ThresholdFor(uint64_t wanted, int64_t n_blocks, int channels, int threads,
                      DetailsOf&& details_of, const std::function<void()>& tick) {
  auto pass = [&](auto key_of) {
    std::vector<Histogram> hist(threads);
    ParallelForWithThread(n_blocks, threads, [&](int64_t b, int thread) {
      const BlockDetails& bd = details_of(b, thread);
      Histogram& h = hist[thread];
      for (int c = 0; c < kCellsPerBlock; ++c)
        for (int p = 0; p < kDetailsPerCell; ++p) {
          const uint32_t bits = MagnitudeBits(bd, channels, c, p);
          if (bits == 0) continue;
          const int64_t key = key_of(bits);
          if (key >= 0) ++h.bins[key];
          ++h.nonzero;
        }
      tick();
    });
    for (int t = 1; t < threads; ++t) {
      for (int i = 0; i < 65536; ++i) hist[0].bins[i] += hist[t].bins[i];
      hist[0].nonzero += hist[t].nonzero;
    }
    return std::move(hist[0]);
  };
  const Histogram top = pass([](uint32_t bits) { return int64_t{bits >> 16}; });
  if (wanted >= top.nonzero) return 0;  // every non-zero detail survives
  uint64_t above = 0;
  int key = 65535;
  while (key > 0 && above + top.bins[key] < wanted) above += top.bins[key--];
  // Bins above `key` hold `above` < wanted; resolve within bin `key`.
  const uint32_t k = static_cast<uint32_t>(key);
  const Histogram low =
      pass([k](uint32_t bits) { return (bits >> 16) == k ? int64_t{bits & 0xffff} : int64_t{-1}; });
  uint32_t threshold = (k << 16) | 0xffffu;
  uint64_t count = above;
  for (int l = 65535; l >= 0; --l) {
    if (count + low.bins[l] > wanted) break;
    count += low.bins[l];
    threshold = (k << 16) + static_cast<uint32_t>(l);
    threshold = threshold == 0 ? 0 : threshold - 1;
  }
  if (count == above) threshold = (k << 16) | 0xffffu;
  return threshold;
}

void AppendU64(std::vector<uint8_t>& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void StoreI32(uint8_t* out, int32_t v) {
  const auto u = static_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) out[i] = static_cast<uint8_t>(u >> (8 * i));
}

// The header fields that describe the original: geometry, sample ranges, data histogram.
void DescribeOriginal(const Volume& vol, const SampleSource& source, VolumeInfo* info) {
  const int channels = vol.channels;
  info->dims = vol.dims;
  info->spacing = vol.spacing;
  info->voxel_type = vol.type;
  info->channels = channels;
  info->rescale_slope = vol.rescale_slope;
  info->rescale_intercept = vol.rescale_intercept;
  info->fixed_scale = source.fixed_scale();
  info->fixed_offset = source.fixed_offset();
  info->has_orientation = vol.has_orientation;
  info->orientation = vol.orientation;
  info->orientation_source = vol.orientation_source;
  info->details_total = static_cast<uint64_t>(
      std::llround(static_cast<double>(vol.VoxelCount()) * kDetailsPerCell / kVoxelsPerCell));
  std::array<int32_t, 3> lo{INT32_MAX, INT32_MAX, INT32_MAX}, hi{INT32_MIN, INT32_MIN, INT32_MIN};
  int32_t luma_lo = INT32_MAX, luma_hi = INT32_MIN;
  int32_t tmp[3 * kBlockVoxels];
  for (int64_t i = 0, n = vol.VoxelCount(); i < n; ++i) {
    source.Sample(i, tmp);
    for (int ch = 0; ch < channels; ++ch) {
      lo[ch] = std::min(lo[ch], tmp[ch * kBlockVoxels]);
      hi[ch] = std::max(hi[ch], tmp[ch * kBlockVoxels]);
    }
    if (channels == 3) {
      const uint8_t* rgb = vol.data.data() + 3 * i;
      const int32_t l4 = rgb[0] + 2 * rgb[1] + rgb[2];
      luma_lo = std::min(luma_lo, l4);
      luma_hi = std::max(luma_hi, l4);
    }
  }
  info->sample_min = lo;
  info->sample_max = hi;
  const double a = info->SampleScale(), b = info->SampleOffset();
  const int32_t slo = channels == 3 ? luma_lo : lo[0], shi = channels == 3 ? luma_hi : hi[0];
  info->data_min = std::min(slo * a + b, shi * a + b);
  info->data_max = std::max(slo * a + b, shi * a + b);
  const double width = info->data_max - info->data_min;
  for (int64_t i = 0, n = vol.VoxelCount(); i < n; ++i) {
    double d;
    if (channels == 3) {
      const uint8_t* rgb = vol.data.data() + 3 * i;
      d = (rgb[0] + 2 * rgb[1] + rgb[2]) * 0.25;
    } else {
      d = vol.DataValue(i);
    }
    const int bin =
        width > 0 ? std::clamp(static_cast<int>((d - info->data_min) / width * 256), 0, 255) : 0;
    ++info->histogram[bin];
  }
}

// Decodes everything once through the decoder: the measured error, and the scalar (luma4)
// reconstruction the min–max octree is built from (relative to `recon_base`).
void MeasureReconstruction(const Volume& vol, const EncodedVolume& out, int threads,
                           VolumeInfo* info, std::vector<uint16_t>* recon, int32_t* recon_base,
                           const std::function<void()>& tick) {
  const CompressedVolume decoded(*info, out.block_table, {}, out.payload, vol.source);
  const auto& d = vol.dims;
  const int channels = info->channels;
  const auto blocks = info->BlockCounts();
  *recon_base = channels == 3 ? 0 : info->sample_min[0];
  recon->assign(static_cast<size_t>(vol.VoxelCount()), 0);
  struct ErrorSums {
    double sq = 0.0, max_abs = 0.0;
    uint64_t n = 0;
  };
  std::vector<ErrorSums> errors(threads);
  std::vector<std::unique_ptr<CellDecoder>> decoders(threads);
  const double sample_scale = info->SampleScale(), sample_offset = info->SampleOffset();
  ParallelForWithThread(decoded.block_count(), threads, [&](int64_t b, int thread) {
    if (!decoders[thread]) decoders[thread] = std::make_unique<CellDecoder>(decoded);
    const int64_t bx = b % blocks[0], by = (b / blocks[0]) % blocks[1],
                  bz = b / (blocks[0] * blocks[1]);
    int32_t cell[3 * 64];
    ErrorSums& es = errors[thread];
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const auto cc = CellCoords(c);
      const int64_t x0 = bx * 16 + cc[0] * 4, y0 = by * 16 + cc[1] * 4, z0 = bz * 16 + cc[2] * 4;
      if (x0 >= d[0] || y0 >= d[1] || z0 >= d[2]) continue;
      decoders[thread]->DecodeCell(b, c, cell);
      for (int v = 0; v < 64; ++v) {
        const int64_t i = x0 + (v & 3), j = y0 + ((v >> 2) & 3), k = z0 + (v >> 4);
        if (i >= d[0] || j >= d[1] || k >= d[2]) continue;
        const int64_t index = vol.Index(i, j, k);
        if (channels == 3) {
          int32_t rgb[3];
          YCoCgToRgb(cell[v], cell[64 + v], cell[128 + v], &rgb[0], &rgb[1], &rgb[2]);
          const uint8_t* orig = vol.data.data() + 3 * index;
          for (int ch = 0; ch < 3; ++ch) {
            const double e = std::abs(static_cast<double>(rgb[ch] - orig[ch]));
            es.sq += e * e;
            es.max_abs = std::max(es.max_abs, e);
            ++es.n;
          }
          (*recon)[index] = static_cast<uint16_t>(rgb[0] + 2 * rgb[1] + rgb[2]);
        } else {
          const double e =
              std::abs((cell[v] * sample_scale + sample_offset) - vol.DataValue(index));
          es.sq += e * e;
          es.max_abs = std::max(es.max_abs, e);
          ++es.n;
          (*recon)[index] = static_cast<uint16_t>(cell[v] - *recon_base);
        }
      }
    }
    tick();
  });
  ErrorSums all;
  for (const auto& e : errors) {
    all.sq += e.sq;
    all.max_abs = std::max(all.max_abs, e.max_abs);
    all.n += e.n;
  }
  info->rmse = all.n ? std::sqrt(all.sq / static_cast<double>(all.n)) : 0.0;
  info->max_abs_error = all.max_abs;
  double peak = info->data_max - info->data_min;
  if (channels == 3) peak = 255.0;  // error is measured per RGB channel
  info->psnr_db = info->rmse > 0 && peak > 0 ? 20.0 * std::log10(peak / info->rmse)
                                             : std::numeric_limits<double>::infinity();
}

// Min–max octree: per cell the range over the cell and the rim its trilinear samples read
// (the voxel after each base voxel: x0..x0+4 on each axis, clamped to the volume), per block
// the union of its cells (a rim on both sides widened the ranges for nothing).
std::vector<uint8_t> BuildOctree(const Volume& vol, const std::vector<uint16_t>& recon,
                                 int32_t recon_base, const BlockGrid& grid, int threads,
                                 const std::function<void()>& tick) {
  const auto& d = vol.dims;
  std::vector<uint8_t> octree(static_cast<size_t>(grid.BlockCount()) * kOctreeEntryBytes, 0);
  ParallelFor(grid.BlockCount(), threads, [&](int64_t b) {
    int32_t cmin[kCellsPerBlock], cmax[kCellsPerBlock];
    int32_t bmin = INT32_MAX, bmax = INT32_MIN;
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const auto g = grid.CellOf(b, c);
      int64_t lo_i[3], hi_i[3];
      for (int a = 0; a < 3; ++a) {
        lo_i[a] = std::clamp<int64_t>(4 * g[a], 0, d[a] - 1);
        hi_i[a] = std::clamp<int64_t>(4 * g[a] + 4, 0, d[a] - 1);
      }
      int32_t lo = INT32_MAX, hi = INT32_MIN;
      for (int64_t k = lo_i[2]; k <= hi_i[2]; ++k)
        for (int64_t j = lo_i[1]; j <= hi_i[1]; ++j) {
          const uint16_t* row = recon.data() + vol.Index(0, j, k);
          for (int64_t i = lo_i[0]; i <= hi_i[0]; ++i) {
            lo = std::min<int32_t>(lo, row[i]);
            hi = std::max<int32_t>(hi, row[i]);
          }
        }
      cmin[c] = lo + recon_base;
      cmax[c] = hi + recon_base;
      bmin = std::min(bmin, cmin[c]);
      bmax = std::max(bmax, cmax[c]);
    }
    uint8_t* e = &octree[static_cast<size_t>(b) * kOctreeEntryBytes];
    StoreI32(e, bmin);
    StoreI32(e + 4, bmax);
    for (int sc = 0; sc < 8; ++sc) {
      int32_t smin = INT32_MAX, smax = INT32_MIN;
      for (int c = 8 * sc; c < 8 * sc + 8; ++c) {
        smin = std::min(smin, cmin[c]);
        smax = std::max(smax, cmax[c]);
      }
      const auto sc_code = RangeEncode(bmin, bmax, smin, smax, kSupercellCodeLevels);
      e[8 + sc] = static_cast<uint8_t>(sc_code[0] | (sc_code[1] << 4));
      // Cells are coded within the *decoded* supercell range, as the reader will see it.
      const int32_t dmin = RangeCodeMin(bmin, bmax, sc_code[0], kSupercellCodeLevels);
      const int32_t dmax = RangeCodeMax(bmin, bmax, sc_code[1], kSupercellCodeLevels);
      for (int c = 8 * sc; c < 8 * sc + 8; ++c) {
        const auto cc = RangeEncode(dmin, dmax, cmin[c], cmax[c], kCellCodeLevels);
        e[16 + c / 2] =
            static_cast<uint8_t>(e[16 + c / 2] | ((cc[0] | (cc[1] << 2)) << (4 * (c & 1))));
      }
    }
    tick();
  });
  return octree;
}

// The payload and block table from every block's record.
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

// Lossless: plain Haar of the samples, every non-zero detail kept exactly.
void EncodeLossless(const SampleSource& source, const BlockGrid& grid, int threads,
                    EncodedVolume* out, const std::function<void()>& tick) {
  const int channels = source.channels();
  Quantizer q;
  q.lossless = true;
  q.threshold_bits = 0;
  struct Scratch {
    BlockSamples samples;
    std::unique_ptr<BlockDetails> details = std::make_unique<BlockDetails>();
    std::unique_ptr<BlockCodes> codes = std::make_unique<BlockCodes>();
  };
  std::vector<Scratch> scratch(threads);
  std::vector<EncodedBlock> encoded(grid.BlockCount());
  ParallelForWithThread(grid.BlockCount(), threads, [&](int64_t b, int thread) {
    Scratch& s = scratch[thread];
    const auto bc = grid.BlockCoords(b);
    source.GatherBlock(bc[0], bc[1], bc[2], s.samples.v.data());
    int64_t sums[kCellsPerBlock * 3];
    PlainDetails(s.samples, channels, s.details.get(), sums);
    QuantizeBlock(*s.details, channels, q, s.codes.get());
    for (int c = 0; c < kCellsPerBlock; ++c)
      for (int ch = 0; ch < channels; ++ch)
        s.codes->average[c][ch] = static_cast<int32_t>(sums[c * 3 + ch]);
    encoded[b] = WriteBlock(*s.codes, channels);
    tick();
  });
  out->info.threshold = 0;
  out->info.predictor = Predictor::kNone;
  Assemble(encoded, out);
}

// Lossy: residuals against the smooth prediction (lifting.h), one global threshold.
void EncodePredicted(const SampleSource& source, const BlockGrid& grid, double target,
                     double quant_factor, int threads, EncodedVolume* out,
                     const std::function<void()>& tick) {
  VolumeInfo& info = out->info;
  const int channels = source.channels();
  const CellSums sums = SumCells(source, grid, threads);
  PredictionGrid pg(grid, channels);
  struct Scratch {
    BlockSamples samples;
    std::unique_ptr<BlockDetails> details = std::make_unique<BlockDetails>();
    std::unique_ptr<BlockCodes> codes = std::make_unique<BlockCodes>();
  };
  std::vector<Scratch> scratch(threads);
  // A block's residual details against the grid's current averages and groups.
  auto details_of = [&](int64_t b, int thread) -> const BlockDetails& {
    Scratch& s = scratch[thread];
    const auto bc = grid.BlockCoords(b);
    source.GatherBlock(bc[0], bc[1], bc[2], s.samples.v.data());
    float predicted[3 * 64];
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const auto cell = grid.CellOf(b, c);
      pg.PredictedVoxels(cell, predicted);
      for (int ch = 0; ch < channels; ++ch) {
        LevelTwoResidual(pg, sums, grid, cell, ch, s.details->d[ch][c]);
        LevelOneResidual(s.samples, c, ch, predicted + 64 * ch, s.details->d[ch][c]);
      }
    }
    return *s.details;
  };

  // The threshold, searched on the exact averages and groups (the decoded ones follow from it).
  Quantizer q;
  if (target > 0.0) {
    Quantizer exact;
    pg.SetAverages(sums, exact);
    pg.SetExactGroups(sums);
    const uint64_t wanted =
        static_cast<uint64_t>(std::llround(target * static_cast<double>(info.details_total)));
    q = Quantizer::ForThreshold(
        ThresholdFor(wanted, grid.BlockCount(), channels, threads, details_of, tick), quant_factor);
  } else {
    q = Quantizer::ForThreshold(kInfinityBits, quant_factor);
  }

  // Stored averages, then every cell's level-2 codes and decoded groups, then level 1.
  pg.SetAverages(sums, q);
  pg.AllocateGroups();
  // Per grid cell, channel-major: its 7 level-2 codes, and which survive.
  std::vector<int32_t> level2(static_cast<size_t>(grid.CellCount() * channels * kLevel2Details));
  std::vector<uint8_t> level2_mask(static_cast<size_t>(grid.CellCount()));
  ParallelFor(grid.BlockCount(), threads, [&](int64_t b) {
    double details[3][kDetailsPerCell];
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const auto cell = grid.CellOf(b, c);
      const int64_t key = grid.Key(cell);
      for (int ch = 0; ch < channels; ++ch) LevelTwoResidual(pg, sums, grid, cell, ch, details[ch]);
      uint8_t mask = 0;
      int32_t* codes = &level2[static_cast<size_t>(key * channels * kLevel2Details)];
      for (int p = 0; p < kLevel2Details; ++p) {
        double sq = 0;
        for (int ch = 0; ch < channels; ++ch) sq += details[ch][p] * details[ch][p];
        const uint32_t bits = std::bit_cast<uint32_t>(static_cast<float>(std::sqrt(sq) / 8.0));
        const bool keep = bits > q.threshold_bits;
        if (keep) mask = static_cast<uint8_t>(mask | (1u << p));
        for (int ch = 0; ch < channels; ++ch)
          codes[kLevel2Details * ch + p] = keep ? Quantize(details[ch][p], q.step2) : 0;
      }
      level2_mask[static_cast<size_t>(key)] = mask;
      // Decoded groups, exactly as CompressedVolume::CellGroups makes them.
      for (int ch = 0; ch < channels; ++ch) {
        float a27[27];
        pg.Averages27(cell, ch, a27);
        int32_t t[8] = {0};
        for (int p = 0; p < kLevel2Details; ++p)
          t[p + 1] = codes[kLevel2Details * ch + p] * q.step2;
        Hadamard8(t);
        DecodedGroups(a27, mask ? t : nullptr, pg.groups_of(key) + 8 * ch);
      }
    }
  });
  tick();

  std::vector<EncodedBlock> encoded(grid.BlockCount());
  ParallelForWithThread(grid.BlockCount(), threads, [&](int64_t b, int thread) {
    Scratch& s = scratch[thread];
    const BlockDetails& bd = details_of(b, thread);
    QuantizeBlock(bd, channels, q, s.codes.get());
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const int64_t key = grid.Key(grid.CellOf(b, c));
      // Level 2 as decided above (the groups the level-1 residuals were taken against).
      uint64_t m = s.codes->significant[c] & ~uint64_t{127};
      m |= level2_mask[static_cast<size_t>(key)];
      s.codes->significant[c] = m;
      const int32_t* codes = &level2[static_cast<size_t>(key * channels * kLevel2Details)];
      for (int ch = 0; ch < channels; ++ch) {
        for (int p = 0; p < kLevel2Details; ++p)
          s.codes->code[ch][c][p] = codes[kLevel2Details * ch + p];
        s.codes->average[c][ch] =
            q.StoredAverage(sums.cell[static_cast<size_t>(key * channels + ch)]);
      }
    }
    encoded[b] = WriteBlock(*s.codes, channels);
    tick();
  });
  info.threshold = q.threshold_bits >= kInfinityBits ? std::numeric_limits<double>::infinity()
                                                     : std::bit_cast<float>(q.threshold_bits);
  info.step_level1 = q.step1;
  info.step_level2 = q.step2;
  info.average_shift = q.shift;
  info.predictor = Predictor::kLifting;
  if (std::isfinite(info.threshold) && info.threshold > 0) {
    // Artifact-sized steps are about the quantization's scale (docs/codec.md, "Deblocking").
    const auto t = static_cast<float>(info.threshold);
    info.deblock_alpha = 2.0f * t;
    info.deblock_beta = t;
    info.deblock_clip = 0.4f * t;
    info.deblock_weight = 0.6f;
  }
  Assemble(encoded, out);
}

}  // namespace

EncodedVolume Encode(const Volume& vol, const EncodeOptions& options) {
  if (vol.VoxelCount() <= 0) throw Error(vol.source + ": the volume is empty");
  if (vol.channels != 1 && !(vol.channels == 3 && vol.type == VoxelType::kU8))
    throw Error(vol.source + ": only scalar volumes and RGB (3 × u8) volumes are supported");
  volume::CheckFinite(vol);
  if (!(options.target >= 0.0 && options.target <= 1.0))
    throw Error("--target must lie within 0%..100%");

  const SampleSource source(vol);
  BlockGrid grid;
  grid.blocks = VolumeInfo{.dims = vol.dims}.BlockCounts();
  for (int a = 0; a < 3; ++a) grid.cells[a] = 4 * grid.blocks[a];
  const int threads = options.threads > 0 ? options.threads : HardwareThreads();

  EncodedVolume out;
  VolumeInfo& info = out.info;
  DescribeOriginal(vol, source, &info);
  info.target = options.target;
  info.lossless = options.target >= 1.0;

  std::atomic<int64_t> work_done{0};
  const int passes = info.lossless ? 1 : (options.target <= 0.0 ? 2 : 4);
  const int64_t work_total = grid.BlockCount() * (passes + 2) + 1;
  const std::function<void()> tick = [&] {
    const int64_t d = ++work_done;
    if (options.progress && (d & 63) == 0)
      options.progress(static_cast<double>(d) / static_cast<double>(work_total));
  };

  if (info.lossless)
    EncodeLossless(source, grid, threads, &out, tick);
  else
    EncodePredicted(source, grid, options.target, options.quant_factor, threads, &out, tick);

  std::vector<uint16_t> recon;
  int32_t recon_base = 0;
  MeasureReconstruction(vol, out, threads, &info, &recon, &recon_base, tick);
  out.octree = BuildOctree(vol, recon, recon_base, grid, threads, tick);
  if (options.progress) options.progress(1.0);
  return out;
}

namespace {

// How far an encoding is from meeting the request, in dB of PSNR or as the error's log: > 0 when
// it falls short, ≤ 0 when it meets it (the larger of the two when both are asked).
double Shortfall(const VolumeInfo& info, const QualityRequest& request) {
  double s = -std::numeric_limits<double>::infinity();
  if (request.min_psnr_db > 0)
    s = std::max(s, request.min_psnr_db - (std::isfinite(info.psnr_db) ? info.psnr_db : 1e9));
  if (request.max_error > 0) {
    const double e = std::max(info.max_abs_error, request.max_error * 1e-9);
    s = std::max(s, 20.0 * std::log10(e / request.max_error));
  }
  return s;
}

std::string DescribeRequest(const QualityRequest& request) {
  std::string out;
  if (request.min_psnr_db > 0) out += "--psnr " + std::to_string(request.min_psnr_db);
  if (request.max_error > 0)
    out += (out.empty() ? "" : " and ") + std::string("--max-error ") +
           std::to_string(request.max_error);
  return out;
}

}  // namespace

EncodedVolume EncodeForQuality(const Volume& vol, const QualityRequest& request,
                               const EncodeOptions& options, std::vector<double>* tried) {
  if (!request.asked()) throw Error("no quality asked for (--psnr or --max-error)");
  if (!(std::isfinite(request.min_psnr_db) && request.min_psnr_db >= 0 &&
        std::isfinite(request.max_error) && request.max_error >= 0))
    throw Error("--psnr and --max-error must be finite and positive");
  EncodeOptions o = options;
  auto encode = [&](double target) {
    o.target = target;
    if (tried) tried->push_back(target);
    return Encode(vol, o);
  };
  // Error shrinks as the target grows; in log(target) the PSNR is close to a straight line, so
  // a secant step on the measured shortfall gets near in a few encodes, then the bracket halves.
  constexpr double kMin = 1e-4, kTolerance = 1.02;
  double pass_t = 0, fail_t = 0, pass_s = 0, fail_s = 0;
  EncodedVolume best;
  double t =
      std::clamp(options.target > 0 && options.target < 1 ? options.target : 0.07, kMin, 1.0);
  for (int round = 0; round < 24; ++round) {
    EncodedVolume e = encode(t);
    const double s = Shortfall(e.info, request);
    if (s <= 0) {
      pass_t = t;
      pass_s = s;
      best = std::move(e);
    } else {
      if (t >= 1.0)
        throw Error(vol.source + ": " + DescribeRequest(request) +
                    " cannot be met: even lossless (--target 100%) reaches PSNR " +
                    (std::isfinite(e.info.psnr_db) ? std::to_string(e.info.psnr_db) : "inf") +
                    " dB, max error " + std::to_string(e.info.max_abs_error));
      fail_t = t;
      fail_s = s;
    }
    if (pass_t > 0 && fail_t > 0 && pass_t / fail_t <= kTolerance) break;
    if (pass_t > 0 && pass_t <= kMin) break;
    double next;
    if (pass_t > 0 && fail_t > 0) {
      // Secant in log(target) between the bracket's ends, kept inside it; halving where an end
      // is exact (its PSNR infinite: no line to follow).
      const double a = std::log(fail_t), b = std::log(pass_t);
      const double x = pass_s < -100 ? 0.5 * (a + b) : a + (b - a) * fail_s / (fail_s - pass_s);
      const double lo = a + 0.1 * (b - a), hi = b - 0.1 * (b - a);
      next = std::exp(std::clamp(x, lo, hi));
    } else if (pass_t > 0) {
      next = std::max(kMin, pass_t / (1.0 + std::min(1.0, std::max(0.15, -pass_s / 3.0))));
    } else {
      // Short by s dB: about 6 dB per doubling of the kept details at these targets.
      next = std::min(1.0, fail_t * std::pow(2.0, std::clamp(fail_s / 6.0, 0.25, 2.0)));
      if (fail_t >= 0.5) next = 1.0;
    }
    t = next;
  }
  if (pass_t == 0) throw Error(vol.source + ": no target met " + DescribeRequest(request));
  best.info.requested_psnr_db = request.min_psnr_db;
  best.info.requested_max_error = request.max_error;
  return best;
}

}  // namespace zc::codec
