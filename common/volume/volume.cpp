#include "common/volume/volume.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::volume {

const char* VoxelTypeName(VoxelType t) {
  switch (t) {
    case VoxelType::kU8:
      return "u8";
    case VoxelType::kU16:
      return "u16";
    case VoxelType::kI16:
      return "i16";
    case VoxelType::kF32:
      return "f32";
  }
  return "?";
}

VoxelType ParseVoxelType(const std::string& name) {
  const std::string n = ToLower(Trim(name));
  if (n == "u8" || n == "uint8") return VoxelType::kU8;
  if (n == "u16" || n == "uint16") return VoxelType::kU16;
  if (n == "i16" || n == "int16") return VoxelType::kI16;
  if (n == "f32" || n == "float32" || n == "float") return VoxelType::kF32;
  throw Error("unknown voxel type '" + name + "' (expected u8, u16, i16 or f32)");
}

size_t VoxelTypeBytes(VoxelType t) {
  switch (t) {
    case VoxelType::kU8:
      return 1;
    case VoxelType::kU16:
      return 2;
    case VoxelType::kI16:
      return 2;
    case VoxelType::kF32:
      return 4;
  }
  return 1;
}

std::string FormatDims(const std::array<int64_t, 3>& dims) {
  return std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]);
}

Affine WorldAffine(const Volume& v) {
  return v.has_orientation ? v.orientation : IndexAffine(v.spacing);
}

void SetOrientation(Volume& v, const Affine& m, OrientationSource source) {
  CheckAffine(m, "'" + v.source + "'");
  v.orientation = m;
  v.has_orientation = source != OrientationSource::kNone;
  v.orientation_source = source;
  v.spacing = ColumnLengths(m);
}

uint64_t PickVolume(Volume& v, int64_t index, int64_t volumes, uint64_t volume_bytes,
                    const std::string& where, const std::string& axis) {
  if (index < 0 || index >= volumes)
    throw Error("--volume-index " + std::to_string(index) + ": " + where + " holds " +
                std::to_string(volumes) + " volume" + (volumes == 1 ? "" : "s") + " (" + axis +
                "); choose 0 to " + std::to_string(volumes - 1));
  if (volumes > 1 && volume_bytes > (uint64_t{1} << 62) / static_cast<uint64_t>(volumes))
    throw Error(where + ": " + axis + " overflows (more than 2^62 bytes)");
  if (volumes > 1)
    v.notices.push_back("'" + v.source + "' holds " + std::to_string(volumes) + " volumes (" +
                        axis + "); reading volume " + std::to_string(index) +
                        " (--volume-index N picks another)");
  return static_cast<uint64_t>(index) * volume_bytes;
}

VolumeSlot LocateVolume(Volume& v, size_t sample_bytes, int64_t index, int64_t volumes,
                        const std::string& where, const std::string& axis) {
  const size_t voxel_bytes = sample_bytes * static_cast<size_t>(v.channels);
  CheckDims(v.dims, voxel_bytes, v.source);
  VolumeSlot slot;
  slot.bytes = static_cast<uint64_t>(v.VoxelCount()) * voxel_bytes;
  slot.offset = PickVolume(v, index, volumes, slot.bytes, where, axis);
  return slot;
}

void CheckDims(const std::array<int64_t, 3>& dims, size_t bytes_per_voxel,
               const std::string& source) {
  const std::string shown = FormatDims(dims);
  for (int a = 0; a < 3; ++a) {
    if (dims[a] <= 0)
      throw Error("'" + source + "': invalid dimensions " + shown +
                  " (every dimension must be positive)");
  }
  // 2^62 keeps every later index computation (int64 voxel indices, byte offsets) exact.
  constexpr uint64_t kLimit = uint64_t{1} << 62;
  uint64_t bytes = bytes_per_voxel;
  for (int a = 0; a < 3; ++a) {
    const uint64_t d = static_cast<uint64_t>(dims[a]);
    if (bytes != 0 && d > kLimit / bytes)
      throw Error("'" + source + "': dimensions " + shown + " overflow (more than 2^62 bytes)");
    bytes *= d;
  }
  if (bytes > kLimit || bytes > std::numeric_limits<size_t>::max())
    throw Error("'" + source + "': dimensions " + shown + " overflow (more than 2^62 bytes)");
}

void CheckConsistent(const Volume& v) {
  const std::string src = "'" + v.source + "'";
  if (v.channels != 1 && v.channels != 3)
    throw Error(src + ": " + std::to_string(v.channels) + " channels (expected 1, or 3 for RGB)");
  if (v.channels == 3 && v.type != VoxelType::kU8)
    throw Error(src + ": RGB volumes must be u8, not " + VoxelTypeName(v.type));
  CheckDims(v.dims, v.BytesPerVoxel(), v.source);
  for (int a = 0; a < 3; ++a) {
    if (!(std::isfinite(v.spacing[a]) && v.spacing[a] > 0.0))
      throw Error(src + ": spacing " + std::to_string(v.spacing[a]) + " along axis " +
                  std::to_string(a) + " must be positive and finite");
  }
  if (!v.has_orientation) CheckAffine(IndexAffine(v.spacing), src);  // what a render will use
  if (v.has_orientation) {
    CheckAffine(v.orientation, src);
    const std::array<double, 3> s = ColumnLengths(v.orientation);
    for (int a = 0; a < 3; ++a)
      if (std::fabs(s[a] - v.spacing[a]) > 1e-6 * s[a])
        throw Error(src + ": spacing " + std::to_string(v.spacing[a]) + " along axis " +
                    std::to_string(a) + " differs from the orientation's " + std::to_string(s[a]));
  }
  if (!std::isfinite(v.rescale_slope) || v.rescale_slope == 0.0 ||
      !std::isfinite(v.rescale_intercept))
    throw Error(src + ": invalid rescale slope " + std::to_string(v.rescale_slope) +
                " / intercept " + std::to_string(v.rescale_intercept));
  if (v.data.size() != v.ByteSize())
    throw Error(src + ": holds " + std::to_string(v.data.size()) + " bytes of voxel data, " +
                FormatDims(v.dims) + " " + VoxelTypeName(v.type) + " needs " +
                std::to_string(v.ByteSize()));
}

ValueRange StoredRange(const Volume& v) {
  const int64_t n = v.VoxelCount() * v.channels;
  if (n <= 0 || v.data.size() < v.ByteSize()) return {};
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  auto scan = [&](auto tag) {
    using T = decltype(tag);
    T tlo = std::numeric_limits<T>::max();
    T thi = std::numeric_limits<T>::lowest();
    const uint8_t* p = v.data.data();
    for (int64_t i = 0; i < n; ++i, p += sizeof(T)) {
      T x;
      std::memcpy(&x, p, sizeof(T));
      tlo = std::min(tlo, x);
      thi = std::max(thi, x);
    }
    lo = static_cast<double>(tlo);
    hi = static_cast<double>(thi);
  };
  switch (v.type) {
    case VoxelType::kU8:
      scan(uint8_t{});
      break;
    case VoxelType::kU16:
      scan(uint16_t{});
      break;
    case VoxelType::kI16:
      scan(int16_t{});
      break;
    case VoxelType::kF32:
      scan(float{});
      break;
  }
  return {lo, hi};
}

void CheckFinite(const Volume& v) {
  if (v.type != VoxelType::kF32) return;
  const size_t n = std::min(v.data.size() / sizeof(float),
                            static_cast<size_t>(v.VoxelCount()) * static_cast<size_t>(v.channels));
  for (size_t i = 0; i < n; ++i) {
    float x;
    std::memcpy(&x, &v.data[i * sizeof(float)], sizeof(float));
    if (!std::isfinite(x)) {
      const int64_t voxel = static_cast<int64_t>(i) / v.channels;
      const int64_t nx = std::max<int64_t>(v.dims[0], 1), ny = std::max<int64_t>(v.dims[1], 1);
      throw Error("'" + v.source + "': voxel (" + std::to_string(voxel % nx) + "," +
                  std::to_string((voxel / nx) % ny) + "," + std::to_string(voxel / (nx * ny)) +
                  ") is " + (std::isnan(x) ? "NaN" : "infinite") +
                  "; float volumes must be finite");
    }
  }
}

}  // namespace zc::volume
