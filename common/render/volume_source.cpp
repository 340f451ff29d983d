#include "common/render/volume_source.h"

#include <algorithm>
#include <cmath>
#include <cstring>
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

WorldFrame FrameOf(const codec::VolumeInfo& info) {
  return WorldFrame(info.dims,
                    info.has_orientation ? info.orientation : volume::IndexAffine(info.spacing));
}

CompressedSource::CompressedSource(const codec::CompressedVolume& volume) : volume_(volume) {
  const codec::VolumeInfo& info = volume.info();
  ZC_CHECK(volume.has_octree());
  dims_ = info.dims;
  frame_ = FrameOf(info);
  spacing_ = frame_.spacing();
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
  // A null cell is constant only without prediction (a lossless file's null cells); a lossy
  // one's is its smooth prediction, bounded by the coded range alone.
  const bool constant = !rgb_ && !volume_.predicted() && volume_.CellIsNull(block, cell);
  return ToData(constant ? NullCellRange(block, cell, coded) : coded);
}

ValueRange CompressedSource::CellRangeBound(int64_t block, int cell) const {
  return ToData(volume_.CellRange(block, cell));
}

// A null cell of a file without prediction holds one value, and the rim its samples read (the voxel
// after each of their base voxels, clamped to the volume) lies in the cells after it on each axis:
// their single values when null, else their coded ranges. The hull of those, within the coded
// range, is as safe and often much tighter: coded bounds lie on a 3-step scale of the supercell's
// range.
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
    if (volume_.CellIsNull(nb, nc)) {  // constant too: the file has no prediction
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

namespace {

// One stored value of type T at byte offset `off` (the volume's bytes hold native-endian T).
template <typename T>
double Stored(const uint8_t* data, size_t off) {
  T x;
  std::memcpy(&x, data + off, sizeof x);
  return static_cast<double>(x);
}

// The cell-ordered values of a volume of stored type T: per block, per cell, 64 voxels x
// fastest, `vpv` floats each (scalar: the data value; RGB: R, G, B, then the luma R + 2G + B
// over 4), coordinates past the volume clamped to its last voxel.
template <typename T>
void GatherCells(const volume::Volume& v, int vpv, const std::array<int64_t, 3>& bc, float* out) {
  const auto& d = v.dims;
  const uint8_t* data = v.data.data();
  const size_t voxel_bytes = v.BytesPerVoxel();
  for (int64_t bz = 0; bz < bc[2]; ++bz)
    for (int64_t by = 0; by < bc[1]; ++by)
      for (int64_t bx = 0; bx < bc[0]; ++bx)
        for (int c = 0; c < 64; ++c) {
          const auto cc = codec::CellCoords(c);
          const int64_t x0 = bx * 16 + cc[0] * 4, y0 = by * 16 + cc[1] * 4,
                        z0 = bz * 16 + cc[2] * 4;
          int64_t xs[4];
          for (int i = 0; i < 4; ++i) xs[i] = std::min(x0 + i, d[0] - 1);
          for (int z = 0; z < 4; ++z)
            for (int y = 0; y < 4; ++y) {
              const int64_t row =
                  d[0] * (std::min(y0 + y, d[1] - 1) + d[1] * std::min(z0 + z, d[2] - 1));
              for (int x = 0; x < 4; ++x, out += vpv) {
                const size_t off = static_cast<size_t>(row + xs[x]) * voxel_bytes;
                if (vpv == 1) {
                  out[0] = static_cast<float>(Stored<T>(data, off) * v.rescale_slope +
                                              v.rescale_intercept);
                } else {
                  const double r = Stored<T>(data, off), g = Stored<T>(data, off + sizeof(T)),
                               b = Stored<T>(data, off + 2 * sizeof(T));
                  out[0] = static_cast<float>(r);
                  out[1] = static_cast<float>(g);
                  out[2] = static_cast<float>(b);
                  out[3] = static_cast<float>((r + 2 * g + b) * 0.25);
                }
              }
            }
        }
}

// 256 bins of the classification value over [lo, hi], from the volume's own voxels.
template <typename T>
void Histogram(const volume::Volume& v, bool rgb, double lo, double hi,
               std::vector<uint64_t>* bins) {
  const uint8_t* data = v.data.data();
  const size_t voxel_bytes = v.BytesPerVoxel();
  const double width = hi - lo;
  for (int64_t i = 0; i < v.VoxelCount(); ++i) {
    const size_t off = static_cast<size_t>(i) * voxel_bytes;
    const double x = rgb ? (Stored<T>(data, off) + 2 * Stored<T>(data, off + sizeof(T)) +
                            Stored<T>(data, off + 2 * sizeof(T))) *
                               0.25
                         : Stored<T>(data, off) * v.rescale_slope + v.rescale_intercept;
    const int bin = width > 0 ? std::clamp(static_cast<int>((x - lo) / width * 256), 0, 255) : 0;
    ++(*bins)[bin];
  }
}

template <typename F>
void ForStoredType(volume::VoxelType t, F&& f) {
  switch (t) {
    case volume::VoxelType::kU8:
      return f(uint8_t{});
    case volume::VoxelType::kU16:
      return f(uint16_t{});
    case volume::VoxelType::kI16:
      return f(int16_t{});
    case volume::VoxelType::kF32:
      return f(float{});
  }
}

}  // namespace

DenseSource::DenseSource(const volume::Volume& v) {
  if (v.channels != 1 && v.channels != 3) throw Error(v.source + ": 1 or 3 channels expected");
  volume::CheckFinite(v);
  dims_ = v.dims;
  frame_ = WorldFrame(v.dims, volume::WorldAffine(v));
  spacing_ = frame_.spacing();
  rgb_ = v.channels == 3;
  const int vpv = values_per_voxel();
  const auto bc = block_counts();
  const int64_t nb = bc[0] * bc[1] * bc[2];
  values_ = AllocateLarge(static_cast<size_t>(nb) * 64 * 64 * vpv * sizeof(float), false);
  float* values = reinterpret_cast<float*>(values_.get());
  ForStoredType(v.type, [&](auto t) { GatherCells<decltype(t)>(v, vpv, bc, values); });
  const auto& d = dims_;
  // The classification value of voxel q of a cell's values.
  const auto value = [&](const float* cell, int q) {
    return static_cast<double>(cell[q * vpv + vpv - 1]);
  };
  // Exact ranges per cell over the voxels its samples read: the cell and the voxel after it on
  // each axis, clamped (so the first x, y or z plane, row or voxel of each of the 7 cells after
  // it that starts inside the volume); unions for supercells and blocks.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  blocks_.resize(nb);
  supercells_.resize(nb * 8);
  cells_.resize(nb * 64);
  for (int64_t b = 0; b < nb; ++b) {
    const int64_t bx = b % bc[0], by = (b / bc[0]) % bc[1], bz = b / (bc[0] * bc[1]);
    ValueRange br{INFINITY, -INFINITY};
    for (int c = 0; c < 64; ++c) {
      const auto cc = codec::CellCoords(c);
      const int64_t g[3] = {bx * 4 + cc[0], by * 4 + cc[1], bz * 4 + cc[2]};
      const float* own = CellValues(b, c);
      ValueRange r{INFINITY, -INFINITY};
      for (int q = 0; q < 64; ++q) {
        r.min = std::min(r.min, value(own, q));
        r.max = std::max(r.max, value(own, q));
      }
      lo = std::min(lo, r.min);
      hi = std::max(hi, r.max);
      if (4 * g[0] > d[0] - 1 || 4 * g[1] > d[1] - 1 || 4 * g[2] > d[2] - 1) {
        r = {value(own, 0), value(own, 0)};  // a padding-only cell: never sampled
      } else {
        for (int q = 1; q < 8; ++q) {
          const int dx = q & 1, dy = q >> 1 & 1, dz = q >> 2 & 1;
          if (4 * (g[0] + dx) > d[0] - 1 || 4 * (g[1] + dy) > d[1] - 1 ||
              4 * (g[2] + dz) > d[2] - 1)
            continue;  // past the last voxel: its reads clamp into this cell's voxels
          int64_t nb_index;
          int nc;
          PartCell(bc[0], bc[1], g[0], g[1], g[2], q, &nb_index, &nc);
          const float* next = CellValues(nb_index, nc);
          // Its first plane along each axis it lies after this cell on, all 4 along the others.
          for (int z = 0; z < (dz ? 1 : 4); ++z)
            for (int y = 0; y < (dy ? 1 : 4); ++y)
              for (int x = 0; x < (dx ? 1 : 4); ++x) {
                const double s = value(next, x + 4 * y + 16 * z);
                r.min = std::min(r.min, s);
                r.max = std::max(r.max, s);
              }
        }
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
  range_ = {lo, hi};
  histogram_.assign(256, 0);
  ForStoredType(v.type, [&](auto t) { Histogram<decltype(t)>(v, rgb_, lo, hi, &histogram_); });
}

std::unique_ptr<SourceThread> DenseSource::OpenThread(size_t) const {
  return std::make_unique<DenseThread>(*this);
}

}  // namespace zc::render
