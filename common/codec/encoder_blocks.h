// The encoder's per-block machinery, shared by its three phase encoders (encoder.cpp): the
// volume as codec samples, the block grid, a block's details and the quantizer that turns them
// into the block record of block_record.h, and the histogram search for the global threshold.
// Internal to the encoder; what runs per voxel or per detail stays inline here.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "common/codec/compressed_volume.h"
#include "common/codec/encoder.h"
#include "common/codec/format.h"
#include "common/util/parallel.h"
#include "common/volume/volume.h"

namespace zc::codec::detail {

inline constexpr int kBlockVoxels = kBlockEdge * kBlockEdge * kBlockEdge;
inline constexpr uint32_t kInfinityBits = 0x7f800000u;
inline const double kSqrt8 = std::sqrt(8.0);

// The volume as integer codec samples (format.h), gathered block by block.
class SampleSource {
 public:
  explicit SampleSource(const volume::Volume& v) : v_(v), channels_(v.channels) {
    if (v.type == volume::VoxelType::kF32) {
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
      case volume::VoxelType::kU8:
        if (channels_ == 3) {
          const uint8_t* rgb = p + 3 * index;
          RgbToYCoCg(rgb[0], rgb[1], rgb[2], &out[0], &out[kBlockVoxels], &out[2 * kBlockVoxels]);
        } else {
          out[0] = p[index];
        }
        return;
      case volume::VoxelType::kU16: {
        uint16_t u;
        std::memcpy(&u, p + 2 * index, 2);
        out[0] = u;
        return;
      }
      case volume::VoxelType::kI16: {
        int16_t s;
        std::memcpy(&s, p + 2 * index, 2);
        out[0] = s;
        return;
      }
      case volume::VoxelType::kF32: {
        float f;
        std::memcpy(&f, p + 4 * index, 4);
        out[0] = static_cast<int32_t>(std::lround((static_cast<double>(f) - fmin_) / fscale_));
        return;
      }
    }
  }

 private:
  const volume::Volume& v_;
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

// A block's record and what the block table and the header count of it.
struct EncodedBlock {
  std::vector<uint8_t> bytes;
  uint64_t nonnull = 0;
  uint64_t kept = 0;
};

// Haar details of the samples themselves (lossless).
void PlainDetails(const BlockSamples& s, int channels, BlockDetails* bd, int64_t* cell_sums);

// Codes of one block from its details and the quantizer (averages filled by the caller).
void QuantizeBlock(const BlockDetails& bd, int channels, const Quantizer& q, BlockCodes* bk);

// The block record of block_record.h.
EncodedBlock WriteBlock(const BlockCodes& bk, int channels);

// The payload and block table from every block's record.
void Assemble(std::vector<EncodedBlock>& encoded, EncodedVolume* out);

// Counts of detail magnitudes by 16 bits of their float bits.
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

}  // namespace zc::codec::detail
