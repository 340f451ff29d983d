#include "common/codec/encoder.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>

#include "common/codec/bits.h"
#include "common/codec/block_record.h"
#include "common/codec/compressed_volume.h"
#include "common/codec/haar.h"
#include "common/util/check.h"
#include "common/util/parallel.h"

namespace zc::codec {
namespace {

using volume::Volume;
using volume::VoxelType;

constexpr int kBlockVoxels = kBlockEdge * kBlockEdge * kBlockEdge;
constexpr uint32_t kInfinityBits = 0x7f800000u;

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

// Haar coefficients of one block: per channel and cell, t[8] (level 2, t[0] = cell sum) and
// s[8][8] (level 1 per group, s[g][0] unused after level 2).
struct BlockCoefficients {
  int32_t t[3][kCellsPerBlock][8];
  int32_t s[3][kCellsPerBlock][8][8];
};

void TransformBlock(const int32_t* samples, int channels, BlockCoefficients* out) {
  for (int ch = 0; ch < channels; ++ch) {
    const int32_t* v = samples + ch * kBlockVoxels;
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const auto cc = CellCoords(c);
      int32_t* t = out->t[ch][c];
      for (int g = 0; g < 8; ++g) {
        int32_t* s = out->s[ch][c][g];
        for (int e = 0; e < 8; ++e) {
          const int x = 4 * cc[0] + 2 * (g & 1) + (e & 1);
          const int y = 4 * cc[1] + 2 * ((g >> 1) & 1) + ((e >> 1) & 1);
          const int z = 4 * cc[2] + 2 * ((g >> 2) & 1) + ((e >> 2) & 1);
          s[e] = v[x + kBlockEdge * (y + kBlockEdge * z)];
        }
        Hadamard8(s);
        t[g] = s[0];
      }
      Hadamard8(t);
    }
  }
}

// Detail coefficient of channel ch at position p (0..62) of cell c.
inline int32_t Detail(const BlockCoefficients& bc, int ch, int c, int p) {
  if (p < kLevel2Details) return bc.t[ch][c][p + 1];
  const int q = p - kLevel2Details;
  return bc.s[ch][c][q / 7][q % 7 + 1];
}

// Orthonormal magnitude of a detail position across channels, as float bits (monotonic).
inline uint32_t MagnitudeBits(const BlockCoefficients& bc, int channels, int c, int p) {
  const double norm = p < kLevel2Details ? 1.0 / 8.0 : 1.0 / std::sqrt(8.0);
  double m;
  if (channels == 1) {
    m = std::abs(static_cast<double>(Detail(bc, 0, c, p))) * norm;
  } else {
    double sq = 0.0;
    for (int ch = 0; ch < channels; ++ch) {
      const double d = Detail(bc, ch, c, p);
      sq += d * d;
    }
    m = std::sqrt(sq) * norm;
  }
  return std::bit_cast<uint32_t>(static_cast<float>(m));
}

inline int32_t Quantize(int32_t coefficient, int32_t step) {
  if (step == 1) return coefficient;
  const int64_t half = step / 2;
  return coefficient >= 0
             ? static_cast<int32_t>((coefficient + half) / step)
             : -static_cast<int32_t>((-static_cast<int64_t>(coefficient) + half) / step);
}

struct EncodeParams {
  bool lossless = false;
  uint32_t threshold_bits = kInfinityBits;  // keep magnitudes with bits > this
  int32_t step1 = 1, step2 = 1;
  int shift = 0;
};

struct EncodedBlock {
  std::vector<uint8_t> bytes;
  uint64_t nonnull = 0;
  uint64_t kept = 0;
};

EncodedBlock EncodeBlock(const BlockCoefficients& bc, int channels, const EncodeParams& ep) {
  EncodedBlock out;
  // Significance and codes.
  uint64_t sig[kCellsPerBlock];  // bit p: position p survives
  int n2[kCellsPerBlock], n1[kCellsPerBlock];
  int64_t max2 = 0, max1 = 0;
  int32_t avg[kCellsPerBlock][3];
  int64_t avg_lo[3], avg_hi[3];
  for (int ch = 0; ch < channels; ++ch) {
    avg_lo[ch] = INT64_MAX;
    avg_hi[ch] = INT64_MIN;
  }
  for (int c = 0; c < kCellsPerBlock; ++c) {
    uint64_t m = 0;
    for (int p = 0; p < kDetailsPerCell; ++p) {
      bool keep;
      if (ep.lossless) {
        keep = false;
        for (int ch = 0; ch < channels; ++ch) keep |= Detail(bc, ch, c, p) != 0;
      } else {
        keep = MagnitudeBits(bc, channels, c, p) > ep.threshold_bits;
      }
      if (!keep) continue;
      m |= 1ull << p;
      for (int ch = 0; ch < channels; ++ch) {
        const int64_t code = std::abs(static_cast<int64_t>(
            Quantize(Detail(bc, ch, c, p), p < kLevel2Details ? ep.step2 : ep.step1)));
        if (p < kLevel2Details)
          max2 = std::max(max2, code);
        else
          max1 = std::max(max1, code);
      }
    }
    sig[c] = m;
    n2[c] = std::popcount(m & 127);
    n1[c] = std::popcount(m >> kLevel2Details);
    if (m) out.nonnull |= 1ull << c;
    out.kept += static_cast<uint64_t>(n2[c] + n1[c]);
    for (int ch = 0; ch < channels; ++ch) {
      const int64_t t0 = bc.t[ch][c][0];
      const int64_t a = ep.shift == 0 ? t0 : (t0 + (int64_t{1} << (ep.shift - 1))) >> ep.shift;
      avg[c][ch] = static_cast<int32_t>(a);
      avg_lo[ch] = std::min(avg_lo[ch], a);
      avg_hi[ch] = std::max(avg_hi[ch], a);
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
    if (sig[c])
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
        w.Put(static_cast<uint64_t>(avg[c][ch] - avg_lo[ch]), avg_width);
    for (int c = first; c < first + 8; ++c)
      if (sig[c]) w.Put(static_cast<uint64_t>(n2[c] | (n1[c] << 3)), kCellHeaderBits);
    for (int c = first; c < first + 8; ++c) {
      const uint64_t m = sig[c];
      if (!m) continue;
      const uint64_t m2 = m & 127, m1 = m >> kLevel2Details;
      if (n2[c] <= kLevel2ListMax) {
        for (uint64_t r = m2; r; r &= r - 1) w.Put(static_cast<uint64_t>(std::countr_zero(r)), 3);
      } else {
        w.Put(m2, 7);
      }
      if (n1[c] <= kLevel1ListMax) {
        for (uint64_t r = m1; r; r &= r - 1) w.Put(static_cast<uint64_t>(std::countr_zero(r)), 6);
      } else {
        w.Put(m1, 56);
      }
      for (uint64_t r = m2; r; r &= r - 1)
        for (int ch = 0; ch < channels; ++ch)
          w.PutSigned(Quantize(Detail(bc, ch, c, std::countr_zero(r)), ep.step2), w2);
      for (uint64_t r = m1; r; r &= r - 1)
        for (int ch = 0; ch < channels; ++ch)
          w.PutSigned(Quantize(Detail(bc, ch, c, kLevel2Details + std::countr_zero(r)), ep.step1),
                      w1);
    }
  }
  out.bytes = w.Finish();
  return out;
}

struct Histogram {
  std::vector<uint64_t> bins = std::vector<uint64_t>(65536, 0);
  uint64_t nonzero = 0;
};

void AppendU64(std::vector<uint8_t>& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void AppendI32(std::vector<uint8_t>& out, int32_t v) {
  const auto u = static_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(u >> (8 * i)));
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
  const int channels = vol.channels;
  const auto blocks = VolumeInfo{.dims = vol.dims}.BlockCounts();
  const int64_t n_blocks = blocks[0] * blocks[1] * blocks[2];
  const int threads = options.threads > 0 ? options.threads : HardwareThreads();

  EncodedVolume out;
  VolumeInfo& info = out.info;
  info.dims = vol.dims;
  info.spacing = vol.spacing;
  info.voxel_type = vol.type;
  info.channels = channels;
  info.rescale_slope = vol.rescale_slope;
  info.rescale_intercept = vol.rescale_intercept;
  info.fixed_scale = source.fixed_scale();
  info.fixed_offset = source.fixed_offset();
  info.has_orientation = vol.has_orientation;
  info.orientation = vol.orientation;
  info.orientation_source = vol.orientation_source;
  info.target = options.target;
  info.lossless = options.target >= 1.0;
  info.details_total = static_cast<uint64_t>(
      std::llround(static_cast<double>(vol.VoxelCount()) * kDetailsPerCell / kVoxelsPerCell));

  // Sample ranges and the data histogram (scalar value or luma) of the original.
  {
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
    info.sample_min = lo;
    info.sample_max = hi;
    const double a = info.SampleScale(), b = info.SampleOffset();
    const int32_t slo = channels == 3 ? luma_lo : lo[0], shi = channels == 3 ? luma_hi : hi[0];
    info.data_min = std::min(slo * a + b, shi * a + b);
    info.data_max = std::max(slo * a + b, shi * a + b);
    const double width = info.data_max - info.data_min;
    for (int64_t i = 0, n = vol.VoxelCount(); i < n; ++i) {
      double d;
      if (channels == 3) {
        const uint8_t* rgb = vol.data.data() + 3 * i;
        d = (rgb[0] + 2 * rgb[1] + rgb[2]) * 0.25;
      } else {
        d = vol.DataValue(i);
      }
      const int bin =
          width > 0 ? std::clamp(static_cast<int>((d - info.data_min) / width * 256), 0, 255) : 0;
      ++info.histogram[bin];
    }
  }

  std::atomic<int64_t> work_done{0};
  const int passes = info.lossless || options.target <= 0.0 ? 1 : 3;
  const int64_t work_total = n_blocks * (passes + 2);
  auto tick = [&] {
    const int64_t d = ++work_done;
    if (options.progress && (d & 63) == 0)
      options.progress(static_cast<double>(d) / static_cast<double>(work_total));
  };

  // Per-thread scratch: samples and coefficients of one block.
  struct Scratch {
    std::vector<int32_t> samples = std::vector<int32_t>(3 * kBlockVoxels);
    std::unique_ptr<BlockCoefficients> coeffs = std::make_unique<BlockCoefficients>();
  };
  std::vector<Scratch> scratch(threads);
  auto transform = [&](int64_t b, int thread) -> const BlockCoefficients& {
    Scratch& s = scratch[thread];
    const int64_t bx = b % blocks[0], by = (b / blocks[0]) % blocks[1],
                  bz = b / (blocks[0] * blocks[1]);
    source.GatherBlock(bx, by, bz, s.samples.data());
    TransformBlock(s.samples.data(), channels, s.coeffs.get());
    return *s.coeffs;
  };

  // Threshold: the magnitude above which `target` of the details survive, found with a
  // histogram of float bit patterns (top 16 bits, then the low 16 bits of the boundary bin).
  EncodeParams ep;
  ep.lossless = info.lossless;
  if (info.lossless) {
    ep.threshold_bits = 0;
  } else if (options.target > 0.0) {
    const uint64_t wanted = static_cast<uint64_t>(
        std::llround(options.target * static_cast<double>(info.details_total)));
    auto histogram_pass = [&](auto key_of) {
      std::vector<Histogram> hist(threads);
      ParallelForWithThread(n_blocks, threads, [&](int64_t b, int thread) {
        const BlockCoefficients& bc = transform(b, thread);
        Histogram& h = hist[thread];
        for (int c = 0; c < kCellsPerBlock; ++c)
          for (int p = 0; p < kDetailsPerCell; ++p) {
            const uint32_t bits = MagnitudeBits(bc, channels, c, p);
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
    const Histogram top = histogram_pass([](uint32_t bits) { return int64_t{bits >> 16}; });
    if (wanted >= top.nonzero) {
      ep.threshold_bits = 0;  // every non-zero detail survives
    } else {
      uint64_t above = 0;
      int key = 65535;
      while (key > 0 && above + top.bins[key] < wanted) above += top.bins[key--];
      // Bins above `key` hold `above` < wanted; resolve within bin `key`.
      const uint32_t k = static_cast<uint32_t>(key);
      const Histogram low = histogram_pass(
          [k](uint32_t bits) { return (bits >> 16) == k ? int64_t{bits & 0xffff} : int64_t{-1}; });
      uint32_t threshold = (k << 16) | 0xffffu;
      uint64_t count = above;
      for (int l = 65535; l >= 0; --l) {
        if (count + low.bins[l] > wanted) break;
        count += low.bins[l];
        threshold = (k << 16) + static_cast<uint32_t>(l);
        threshold = threshold == 0 ? 0 : threshold - 1;
      }
      if (count == above) threshold = (k << 16) | 0xffffu;
      ep.threshold_bits = threshold;
    }
    const double t = std::bit_cast<float>(ep.threshold_bits);
    const double q = t * options.quant_factor;
    ep.step2 = static_cast<int32_t>(std::max<int64_t>(1, std::llround(q * 8.0)));
    ep.step1 = static_cast<int32_t>(std::max<int64_t>(1, std::llround(q * std::sqrt(8.0))));
    ep.shift = std::clamp(static_cast<int>(std::floor(std::log2(std::max(1, ep.step1)))), 0, 6);
  } else {
    ep.threshold_bits = kInfinityBits;
    ep.shift = 6;
  }
  info.threshold = ep.threshold_bits >= kInfinityBits ? std::numeric_limits<double>::infinity()
                                                      : std::bit_cast<float>(ep.threshold_bits);
  info.step_level1 = ep.step1;
  info.step_level2 = ep.step2;
  info.average_shift = ep.shift;

  // Encode every block.
  std::vector<EncodedBlock> encoded(n_blocks);
  ParallelForWithThread(n_blocks, threads, [&](int64_t b, int thread) {
    encoded[b] = EncodeBlock(transform(b, thread), channels, ep);
    tick();
  });
  uint64_t total = 0, kept = 0;
  for (const auto& e : encoded) total += e.bytes.size();
  out.payload.reserve(total + 8);
  out.block_table.reserve(n_blocks * kBlockEntryBytes);
  for (auto& e : encoded) {
    AppendU64(out.block_table, out.payload.size());
    AppendU64(out.block_table, e.nonnull);
    out.payload.insert(out.payload.end(), e.bytes.begin(), e.bytes.end());
    kept += e.kept;
    std::vector<uint8_t>().swap(e.bytes);
  }
  out.payload.resize(out.payload.size() + 8, 0);
  info.details_kept = kept;

  // Decode everything once: the measured error, and the scalar (luma4) reconstruction the
  // min–max octree is built from.
  const CompressedVolume decoded(info, out.block_table, {}, out.payload, vol.source);
  const auto& d = vol.dims;
  const int32_t recon_base = channels == 3 ? 0 : info.sample_min[0];
  std::vector<uint16_t> recon(static_cast<size_t>(vol.VoxelCount()));
  struct ErrorSums {
    double sq = 0.0, max_abs = 0.0;
    uint64_t n = 0;
  };
  std::vector<ErrorSums> errors(threads);
  const double sample_scale = info.SampleScale(), sample_offset = info.SampleOffset();
  ParallelForWithThread(n_blocks, threads, [&](int64_t b, int thread) {
    const int64_t bx = b % blocks[0], by = (b / blocks[0]) % blocks[1],
                  bz = b / (blocks[0] * blocks[1]);
    int32_t cell[3 * 64];
    ErrorSums& es = errors[thread];
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const auto cc = CellCoords(c);
      const int64_t x0 = bx * 16 + cc[0] * 4, y0 = by * 16 + cc[1] * 4, z0 = bz * 16 + cc[2] * 4;
      if (x0 >= d[0] || y0 >= d[1] || z0 >= d[2]) continue;
      decoded.DecodeCell(b, c, cell);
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
          recon[index] = static_cast<uint16_t>(rgb[0] + 2 * rgb[1] + rgb[2]);
        } else {
          const double e =
              std::abs((cell[v] * sample_scale + sample_offset) - vol.DataValue(index));
          es.sq += e * e;
          es.max_abs = std::max(es.max_abs, e);
          ++es.n;
          recon[index] = static_cast<uint16_t>(cell[v] - recon_base);
        }
      }
    }
    tick();
  });
  {
    ErrorSums all;
    for (const auto& e : errors) {
      all.sq += e.sq;
      all.max_abs = std::max(all.max_abs, e.max_abs);
      all.n += e.n;
    }
    info.rmse = all.n ? std::sqrt(all.sq / static_cast<double>(all.n)) : 0.0;
    info.max_abs_error = all.max_abs;
    double peak = info.data_max - info.data_min;
    if (channels == 3) peak = 255.0;  // error is measured per RGB channel
    info.psnr_db = info.rmse > 0 && peak > 0 ? 20.0 * std::log10(peak / info.rmse)
                                             : std::numeric_limits<double>::infinity();
  }

  // Min–max octree: per cell the range over the cell and the rim its trilinear samples read
  // (the voxel after each base voxel: x0..x0+4 on each axis, clamped to the volume), per block
  // the union of its cells. (A rim on both sides, x0−1..x0+4, widened the ranges for nothing:
  // the head at 7% took 2.9–4.5% more samples on three views, docs/render.md.)
  out.octree.resize(n_blocks * kOctreeEntryBytes);
  ParallelFor(n_blocks, threads, [&](int64_t b) {
    const int64_t bx = b % blocks[0], by = (b / blocks[0]) % blocks[1],
                  bz = b / (blocks[0] * blocks[1]);
    int32_t cmin[kCellsPerBlock], cmax[kCellsPerBlock];
    int32_t bmin = INT32_MAX, bmax = INT32_MIN;
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const auto cc = CellCoords(c);
      const int64_t x0 = bx * 16 + cc[0] * 4, y0 = by * 16 + cc[1] * 4, z0 = bz * 16 + cc[2] * 4;
      const int64_t xa = std::clamp<int64_t>(x0, 0, d[0] - 1),
                    xb = std::clamp<int64_t>(x0 + 4, 0, d[0] - 1);
      const int64_t ya = std::clamp<int64_t>(y0, 0, d[1] - 1),
                    yb = std::clamp<int64_t>(y0 + 4, 0, d[1] - 1);
      const int64_t za = std::clamp<int64_t>(z0, 0, d[2] - 1),
                    zb = std::clamp<int64_t>(z0 + 4, 0, d[2] - 1);
      int32_t lo = INT32_MAX, hi = INT32_MIN;
      for (int64_t k = za; k <= zb; ++k)
        for (int64_t j = ya; j <= yb; ++j) {
          const uint16_t* row = recon.data() + vol.Index(0, j, k);
          for (int64_t i = xa; i <= xb; ++i) {
            lo = std::min<int32_t>(lo, row[i]);
            hi = std::max<int32_t>(hi, row[i]);
          }
        }
      cmin[c] = lo + recon_base;
      cmax[c] = hi + recon_base;
      bmin = std::min(bmin, cmin[c]);
      bmax = std::max(bmax, cmax[c]);
    }
    uint8_t* e = &out.octree[b * kOctreeEntryBytes];
    std::vector<uint8_t> tmp;
    AppendI32(tmp, bmin);
    AppendI32(tmp, bmax);
    std::memcpy(e, tmp.data(), 8);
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
  if (options.progress) options.progress(1.0);
  return out;
}

}  // namespace zc::codec
