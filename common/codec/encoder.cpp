// Encode (encoder.h) in its phases: the header fields of the original, the details of every
// block coded losslessly, plainly or against the smooth prediction, then one decode of the
// result for the measured error and the min–max octree. The per-block steps they share are in
// encoder_blocks.h, the prediction's side in prediction_grid.h.
#include "common/codec/encoder.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cfloat>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>

#include "common/codec/compressed_volume.h"
#include "common/codec/encoder_blocks.h"
#include "common/codec/haar.h"
#include "common/codec/lifting.h"
#include "common/codec/prediction_grid.h"
#include "common/util/check.h"
#include "common/util/parallel.h"

namespace zc::codec {
namespace {

using namespace detail;
using volume::Volume;
using volume::VoxelType;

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
  // The renderer's tables take the range in float (BakedTransferFunction).
  if (!(std::fabs(info->data_min) <= FLT_MAX && std::fabs(info->data_max) <= FLT_MAX))
    throw Error("'" + vol.source + "': data values " + std::to_string(info->data_min) + " .. " +
                std::to_string(info->data_max) +
                " (stored values × rescale slope + intercept) are beyond float's range");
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
  // Per block, added in block order below: the sum of a float volume's squared errors then
  // does not depend on which thread took which block (the header is the same on every run).
  std::vector<ErrorSums> errors(static_cast<size_t>(decoded.block_count()));
  std::vector<std::unique_ptr<CellDecoder>> decoders(threads);
  const double sample_scale = info->SampleScale(), sample_offset = info->SampleOffset();
  ParallelForWithThread(decoded.block_count(), threads, [&](int64_t b, int thread) {
    if (!decoders[thread]) decoders[thread] = std::make_unique<CellDecoder>(decoded);
    const int64_t bx = b % blocks[0], by = (b / blocks[0]) % blocks[1],
                  bz = b / (blocks[0] * blocks[1]);
    int32_t cell[3 * 64];
    ErrorSums& es = errors[static_cast<size_t>(b)];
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

// What the header says of a lossy file's quantization and predictor.
void RecordQuantizer(const Quantizer& q, Predictor predictor, VolumeInfo* info) {
  info->threshold = q.threshold_bits >= kInfinityBits ? std::numeric_limits<double>::infinity()
                                                      : std::bit_cast<float>(q.threshold_bits);
  info->step_level1 = q.step1;
  info->step_level2 = q.step2;
  info->average_shift = q.shift;
  info->predictor = predictor;
}

// Lossy without the prediction (--predictor none): plain Haar details of the samples, one global
// threshold. A cell then decodes from its own record alone, at the cost of the steps that
// dropped details leave on cell faces (docs/codec.md).
void EncodePlain(const SampleSource& source, const BlockGrid& grid, double target,
                 double quant_factor, int threads, EncodedVolume* out,
                 const std::function<void()>& tick) {
  VolumeInfo& info = out->info;
  const int channels = source.channels();
  struct Scratch {
    BlockSamples samples;
    std::unique_ptr<BlockDetails> details = std::make_unique<BlockDetails>();
    std::unique_ptr<BlockCodes> codes = std::make_unique<BlockCodes>();
    int64_t sums[kCellsPerBlock * 3];
  };
  std::vector<Scratch> scratch(threads);
  auto details_of = [&](int64_t b, int thread) -> const BlockDetails& {
    Scratch& s = scratch[thread];
    const auto bc = grid.BlockCoords(b);
    source.GatherBlock(bc[0], bc[1], bc[2], s.samples.v.data());
    PlainDetails(s.samples, channels, s.details.get(), s.sums);
    return *s.details;
  };
  Quantizer q = Quantizer::ForThreshold(kInfinityBits, quant_factor);
  if (target > 0.0) {
    const uint64_t wanted =
        static_cast<uint64_t>(std::llround(target * static_cast<double>(info.details_total)));
    q = Quantizer::ForThreshold(
        ThresholdFor(wanted, grid.BlockCount(), channels, threads, details_of, tick), quant_factor);
  }
  std::vector<EncodedBlock> encoded(grid.BlockCount());
  ParallelForWithThread(grid.BlockCount(), threads, [&](int64_t b, int thread) {
    Scratch& s = scratch[thread];
    QuantizeBlock(details_of(b, thread), channels, q, s.codes.get());
    for (int c = 0; c < kCellsPerBlock; ++c)
      for (int ch = 0; ch < channels; ++ch)
        s.codes->average[c][ch] = q.StoredAverage(s.sums[c * 3 + ch]);
    encoded[b] = WriteBlock(*s.codes, channels);
    tick();
  });
  RecordQuantizer(q, Predictor::kNone, &info);
  Assemble(encoded, out);
}

// Every cell's level-2 codes against the stored averages (which survive the threshold), and
// its decoded groups in `pg`, exactly as CompressedVolume::CellGroups makes them: the level-1
// residuals are taken against those.
void DecideLevelTwo(const CellSums& sums, const BlockGrid& grid, const Quantizer& q, int channels,
                    int threads, PredictionGrid& pg, std::vector<int32_t>& level2,
                    std::vector<uint8_t>& level2_mask) {
  level2.assign(static_cast<size_t>(grid.CellCount() * channels * kLevel2Details), 0);
  level2_mask.assign(static_cast<size_t>(grid.CellCount()), 0);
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
      // Decoded groups.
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
}

// The face filter's parameters: artifact-sized steps are about the quantization's scale
// (docs/codec.md, "Deblocking").
void RecordDeblocking(VolumeInfo* info) {
  if (!std::isfinite(info->threshold) || info->threshold <= 0) return;
  const auto t = static_cast<float>(info->threshold);
  info->deblock_alpha = 2.0f * t;
  info->deblock_beta = t;
  info->deblock_clip = 0.4f * t;
  info->deblock_weight = 0.6f;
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
  std::vector<int32_t> level2;
  std::vector<uint8_t> level2_mask;
  DecideLevelTwo(sums, grid, q, channels, threads, pg, level2, level2_mask);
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
  RecordQuantizer(q, Predictor::kLifting, &info);
  RecordDeblocking(&info);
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
  else if (options.predict)
    EncodePredicted(source, grid, options.target, options.quant_factor, threads, &out, tick);
  else
    EncodePlain(source, grid, options.target, options.quant_factor, threads, &out, tick);

  std::vector<uint16_t> recon;
  int32_t recon_base = 0;
  MeasureReconstruction(vol, out, threads, &info, &recon, &recon_base, tick);
  out.octree = BuildOctree(vol, recon, recon_base, grid, threads, tick);
  if (options.progress) options.progress(1.0);
  return out;
}

}  // namespace zc::codec
