#include "common/render/volume_source.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/codec/cell_cache.h"
#include "common/util/check.h"

namespace zc::render {
namespace {

class CompressedThread : public SourceThread {
 public:
  CompressedThread(const codec::CompressedVolume& v, size_t bytes) : cache_(v, bytes) {}
  const float* Cell(int64_t block, int cell) override { return cache_.Get(block, cell); }
  const float* CellIfAtHand(int64_t block, int cell) override { return cache_.Find(block, cell); }
  void FrameStart() override { cache_.GrowIfCrowded(); }
  uint64_t cells_decoded() const override { return cache_.misses(); }
  uint64_t cell_hits() const override { return cache_.hits(); }

 private:
  codec::CellCache cache_;
};

class DenseThread : public SourceThread {
 public:
  explicit DenseThread(const DenseSource& s) : s_(s) {}
  const float* Cell(int64_t block, int cell) override { return s_.CellValues(block, cell); }
  const float* CellIfAtHand(int64_t block, int cell) override { return Cell(block, cell); }
  uint64_t cells_decoded() const override { return 0; }
  uint64_t cell_hits() const override { return 0; }

 private:
  const DenseSource& s_;
};

}  // namespace

CompressedSource::CompressedSource(const codec::CompressedVolume& volume) : volume_(volume) {
  const codec::VolumeInfo& info = volume.info();
  ZC_CHECK(volume.has_octree());
  dims_ = info.dims;
  spacing_ = info.spacing;
  rgb_ = info.IsRgb();
  scale_ = info.SampleScale();
  offset_ = info.SampleOffset();
  range_ = {info.data_min, info.data_max};
  value_scale_ = static_cast<float>(scale_);
  value_offset_ = static_cast<float>(offset_);
  histogram_.assign(info.histogram.begin(), info.histogram.end());
}

ValueRange CompressedSource::ToData(codec::SampleRange r) const {
  const double a = r.min * scale_ + offset_, b = r.max * scale_ + offset_;
  return {std::min(a, b), std::max(a, b)};
}
ValueRange CompressedSource::BlockRange(int64_t block) const {
  return ToData(volume_.BlockRange(block));
}
ValueRange CompressedSource::SupercellRange(int64_t block, int s) const {
  return ToData(volume_.SupercellRange(block, s));
}
ValueRange CompressedSource::CellRange(int64_t block, int cell) const {
  const codec::SampleRange coded = volume_.CellRange(block, cell);
  return ToData(rgb_ || !volume_.CellIsNull(block, cell) ? coded
                                                         : NullCellRange(block, cell, coded));
}

// A null cell's voxels all hold one value, and the rim its samples read (the voxel after each of
// their base voxels, clamped to the volume) lies in the cells after it on each axis: their
// single values when null, else their coded ranges. The hull of those, within the coded range,
// is as safe and often much tighter: coded bounds lie on a 3-step scale of the supercell's range.
codec::SampleRange CompressedSource::NullCellRange(int64_t block, int cell,
                                                   codec::SampleRange coded) const {
  const auto bc = block_counts();
  const auto [lx, ly, lz] = codec::CellCoords(cell);
  const int64_t c[3] = {block % bc[0] * 4 + lx, block / bc[0] % bc[1] * 4 + ly,
                        block / bc[0] / bc[1] * 4 + lz};
  int32_t lo = volume_.NullCellValue(block, cell), hi = lo;
  for (int q = 1; q < 8; ++q) {
    // A neighbour starting past the last voxel is never read: coordinates clamp to it.
    if (4 * (c[0] + (q & 1)) > dims_[0] - 1 || 4 * (c[1] + (q >> 1 & 1)) > dims_[1] - 1 ||
        4 * (c[2] + (q >> 2 & 1)) > dims_[2] - 1)
      continue;
    int64_t nb;
    int nc;
    PartCell(bc[0], bc[1], c[0], c[1], c[2], q, &nb, &nc);
    if (volume_.CellIsNull(nb, nc)) {
      const int32_t v = volume_.NullCellValue(nb, nc);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    } else {
      const codec::SampleRange n = volume_.CellRange(nb, nc);
      lo = std::min(lo, n.min);
      hi = std::max(hi, n.max);
    }
  }
  return {std::max(coded.min, lo), std::min(coded.max, hi)};
}
std::unique_ptr<SourceThread> CompressedSource::OpenThread(size_t cache_bytes) const {
  return std::make_unique<CompressedThread>(volume_, cache_bytes);
}

DenseSource::DenseSource(const volume::Volume& v) {
  if (v.channels != 1 && v.channels != 3) throw Error(v.source + ": 1 or 3 channels expected");
  volume::CheckFinite(v);
  dims_ = v.dims;
  spacing_ = v.spacing;
  rgb_ = v.channels == 3;
  const int vpv = values_per_voxel();
  const auto bc = block_counts();
  const int64_t nb = bc[0] * bc[1] * bc[2];
  values_.resize(static_cast<size_t>(nb) * 64 * 64 * vpv);
  const auto& d = dims_;
  auto value_at = [&](int64_t i, int64_t j, int64_t k, int c) -> float {
    const int64_t idx =
        v.Index(std::min(i, d[0] - 1), std::min(j, d[1] - 1), std::min(k, d[2] - 1));
    if (!rgb_) return static_cast<float>(v.DataValue(idx));
    if (c < 3) return static_cast<float>(v.StoredValue(idx, c));
    return static_cast<float>(
        (v.StoredValue(idx, 0) + 2 * v.StoredValue(idx, 1) + v.StoredValue(idx, 2)) * 0.25);
  };
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int64_t b = 0; b < nb; ++b) {
    const int64_t bx = b % bc[0], by = (b / bc[0]) % bc[1], bz = b / (bc[0] * bc[1]);
    for (int c = 0; c < 64; ++c) {
      const auto cc = codec::CellCoords(c);
      float* out = values_.data() + (b * 64 + c) * 64 * vpv;
      for (int q = 0; q < 64; ++q)
        for (int ch = 0; ch < vpv; ++ch) {
          const float x =
              value_at(bx * 16 + cc[0] * 4 + (q & 3), by * 16 + cc[1] * 4 + ((q >> 2) & 3),
                       bz * 16 + cc[2] * 4 + (q >> 4), ch);
          out[q * vpv + ch] = x;
          if (ch == vpv - 1) {
            lo = std::min(lo, static_cast<double>(x));
            hi = std::max(hi, static_cast<double>(x));
          }
        }
    }
  }
  range_ = {lo, hi};
  // Exact ranges per cell over the voxels its samples read (the cell and the voxel after it on
  // each axis, clamped), unions for supercells and blocks.
  blocks_.resize(nb);
  supercells_.resize(nb * 8);
  cells_.resize(nb * 64);
  for (int64_t b = 0; b < nb; ++b) {
    const int64_t bx = b % bc[0], by = (b / bc[0]) % bc[1], bz = b / (bc[0] * bc[1]);
    ValueRange br{INFINITY, -INFINITY};
    for (int c = 0; c < 64; ++c) {
      const auto cc = codec::CellCoords(c);
      ValueRange r{INFINITY, -INFINITY};
      const int64_t x0 = bx * 16 + cc[0] * 4, y0 = by * 16 + cc[1] * 4, z0 = bz * 16 + cc[2] * 4;
      for (int64_t k = z0; k <= std::min(z0 + 4, d[2] - 1); ++k)
        for (int64_t j = y0; j <= std::min(y0 + 4, d[1] - 1); ++j)
          for (int64_t i = x0; i <= std::min(x0 + 4, d[0] - 1); ++i) {
            const double x = value_at(i, j, k, vpv - 1);
            r.min = std::min(r.min, x);
            r.max = std::max(r.max, x);
          }
      if (!(r.min <= r.max)) {  // a padding-only cell: never sampled
        const double x = value_at(x0, y0, z0, vpv - 1);
        r = {x, x};
      }
      cells_[b * 64 + c] = r;
      ValueRange& s = supercells_[b * 8 + c / 8];
      if (c % 8 == 0) s = r;
      s.min = std::min(s.min, r.min);
      s.max = std::max(s.max, r.max);
      br.min = std::min(br.min, r.min);
      br.max = std::max(br.max, r.max);
    }
    blocks_[b] = br;
  }
  histogram_.assign(256, 0);
  const double width = hi - lo;
  for (int64_t i = 0; i < v.VoxelCount(); ++i) {
    const double x =
        rgb_ ? (v.StoredValue(i, 0) + 2 * v.StoredValue(i, 1) + v.StoredValue(i, 2)) * 0.25
             : v.DataValue(i);
    const int bin = width > 0 ? std::clamp(static_cast<int>((x - lo) / width * 256), 0, 255) : 0;
    ++histogram_[bin];
  }
}

std::unique_ptr<SourceThread> DenseSource::OpenThread(size_t) const {
  return std::make_unique<DenseThread>(*this);
}

}  // namespace zc::render
