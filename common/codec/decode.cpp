#include "common/codec/decode.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "common/util/check.h"
#include "common/util/parallel.h"

namespace zc::codec {

volume::Volume DecodeToVolume(const CompressedVolume& cv, int threads) {
  const VolumeInfo& info = cv.info();
  volume::Volume v;
  v.dims = info.dims;
  v.spacing = info.spacing;
  v.type = info.voxel_type;
  v.channels = info.channels;
  v.rescale_slope = info.rescale_slope;
  v.rescale_intercept = info.rescale_intercept;
  v.has_orientation = info.has_orientation;
  v.orientation = info.orientation;
  v.orientation_source = info.orientation_source;
  v.source = cv.source();
  v.data.resize(v.ByteSize());
  const auto bc = cv.block_counts();
  const auto& d = info.dims;
  const size_t bytes = volume::VoxelTypeBytes(v.type);
  const int n_threads = threads > 0 ? threads : HardwareThreads();
  std::vector<std::unique_ptr<CellDecoder>> decoders(static_cast<size_t>(n_threads));
  ParallelForWithThread(cv.block_count(), n_threads, [&](int64_t b, int thread) {
    if (!decoders[thread]) decoders[thread] = std::make_unique<CellDecoder>(cv);
    const int64_t bx = b % bc[0], by = (b / bc[0]) % bc[1], bz = b / (bc[0] * bc[1]);
    int32_t cell[3 * 64];
    for (int c = 0; c < kCellsPerBlock; ++c) {
      const auto cc = CellCoords(c);
      const int64_t x0 = bx * 16 + cc[0] * 4, y0 = by * 16 + cc[1] * 4, z0 = bz * 16 + cc[2] * 4;
      if (x0 >= d[0] || y0 >= d[1] || z0 >= d[2]) continue;
      decoders[thread]->DecodeCell(b, c, cell);
      for (int q = 0; q < 64; ++q) {
        const int64_t i = x0 + (q & 3), j = y0 + ((q >> 2) & 3), k = z0 + (q >> 4);
        if (i >= d[0] || j >= d[1] || k >= d[2]) continue;
        uint8_t* out = v.data.data() + static_cast<size_t>(v.Index(i, j, k)) * bytes * v.channels;
        switch (v.type) {
          case volume::VoxelType::kU8:
            if (v.channels == 3) {
              int32_t r, g, bl;
              YCoCgToRgb(cell[q], cell[64 + q], cell[128 + q], &r, &g, &bl);
              out[0] = static_cast<uint8_t>(r);
              out[1] = static_cast<uint8_t>(g);
              out[2] = static_cast<uint8_t>(bl);
            } else {
              out[0] = static_cast<uint8_t>(cell[q]);
            }
            break;
          case volume::VoxelType::kU16: {
            const auto u = static_cast<uint16_t>(cell[q]);
            std::memcpy(out, &u, 2);
            break;
          }
          case volume::VoxelType::kI16: {
            const auto s = static_cast<int16_t>(cell[q]);
            std::memcpy(out, &s, 2);
            break;
          }
          case volume::VoxelType::kF32: {
            const auto f = static_cast<float>(info.fixed_offset + cell[q] * info.fixed_scale);
            std::memcpy(out, &f, 4);
            break;
          }
        }
      }
    }
  });
  return v;
}

ErrorStats CompareVolumes(const volume::Volume& a, const volume::Volume& b) {
  if (a.dims != b.dims || a.channels != b.channels)
    throw Error("cannot compare '" + a.source + "' and '" + b.source +
                "': dimensions or channel counts differ");
  ErrorStats s;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  double sq = 0.0;
  const int64_t n = a.VoxelCount();
  for (int64_t i = 0; i < n; ++i)
    for (int c = 0; c < a.channels; ++c) {
      const double x = a.DataValue(i, c), y = b.DataValue(i, c);
      lo = std::min(lo, x);
      hi = std::max(hi, x);
      const double e = std::abs(x - y);
      sq += e * e;
      s.max_abs_error = std::max(s.max_abs_error, e);
    }
  s.rmse = std::sqrt(sq / static_cast<double>(n * a.channels));
  s.peak = hi - lo;
  s.exact = s.max_abs_error == 0.0;
  s.psnr_db = s.rmse > 0 && s.peak > 0 ? 20.0 * std::log10(s.peak / s.rmse)
                                       : std::numeric_limits<double>::infinity();
  return s;
}

std::array<double, 3> FaceRatio(const volume::Volume& a, const volume::Volume& b,
                                double threshold) {
  if (a.dims != b.dims || a.channels != b.channels)
    throw Error("cannot compare '" + a.source + "' and '" + b.source +
                "': dimensions or channel counts differ");
  auto value = [](const volume::Volume& v, int64_t i) {
    if (v.channels != 3) return v.DataValue(i);
    return (v.StoredValue(i, 0) + 2 * v.StoredValue(i, 1) + v.StoredValue(i, 2)) * 0.25;
  };
  std::array<double, 3> out{};
  const auto& d = a.dims;
  for (int axis = 0; axis < 3; ++axis) {
    const int64_t stride = axis == 0 ? 1 : (axis == 1 ? d[0] : d[0] * d[1]);
    double face = 0, inside = 0;
    uint64_t n_face = 0, n_inside = 0;
    for (int64_t k = 0; k < d[2]; ++k)
      for (int64_t j = 0; j < d[1]; ++j)
        for (int64_t i = 0; i < d[0]; ++i) {
          const int64_t along = axis == 0 ? i : (axis == 1 ? j : k);
          if (along + 1 >= d[axis]) continue;
          const int64_t p = a.Index(i, j, k);
          if (!(value(a, p) > threshold)) continue;
          const double step = std::abs(value(b, p + stride) - value(b, p));
          if (along % 4 == 3) {
            face += step;
            ++n_face;
          } else {
            inside += step;
            ++n_inside;
          }
        }
    out[axis] = n_face && n_inside && inside > 0 ? (face / static_cast<double>(n_face)) /
                                                       (inside / static_cast<double>(n_inside))
                                                 : std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

}  // namespace zc::codec
