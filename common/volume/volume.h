// The in-memory volume grid: what every reader produces and every writer and the encoder take.
//
// Voxels keep the file's storage order: index (i, j, k) with i fastest, channels interleaved
// (RGB volumes: 3 channels of u8). The orientation (orientation.h) places them in patient
// space; the renderer applies it, nothing resamples the grid.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "common/volume/orientation.h"

namespace zc::volume {

enum class VoxelType : uint8_t { kU8 = 0, kU16 = 1, kI16 = 2, kF32 = 3 };

const char* VoxelTypeName(VoxelType t);  // "u8", "u16", "i16", "f32"
// Parses "u8|u16|i16|f32" (also "uint8", "uint16", "int16", "float32", "float"); throws zc::Error.
VoxelType ParseVoxelType(const std::string& name);
size_t VoxelTypeBytes(VoxelType t);

struct Volume {
  std::array<int64_t, 3> dims{0, 0, 0};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};  // world units (mm) per voxel, all > 0
  VoxelType type = VoxelType::kU8;
  int channels = 1;  // 1, or 3 for RGB (u8 only)
  // Data units = stored value * rescale_slope + rescale_intercept (NIfTI scl_*, DICOM → HU).
  double rescale_slope = 1.0;
  double rescale_intercept = 0.0;
  // Row-major 4x4 voxel-index → RAS world affine when the file has one (orientation.h); its
  // column lengths are `spacing`. Without one the volume's frame is IndexAffine(spacing).
  bool has_orientation = false;
  Affine orientation{};
  OrientationSource orientation_source = OrientationSource::kNone;
  std::string source;  // where it was read from, for messages
  // One-line remarks a reader made that the user should see (a conversion of the voxel type
  // and its error, a guessed orientation, which of several volumes was taken).
  std::vector<std::string> notices;
  std::vector<uint8_t> data;  // native endianness, size == VoxelCount() * BytesPerVoxel()

  int64_t VoxelCount() const { return dims[0] * dims[1] * dims[2]; }
  size_t BytesPerVoxel() const { return VoxelTypeBytes(type) * static_cast<size_t>(channels); }
  size_t ByteSize() const { return static_cast<size_t>(VoxelCount()) * BytesPerVoxel(); }
  int64_t Index(int64_t i, int64_t j, int64_t k) const { return i + dims[0] * (j + dims[1] * k); }
  // Stored (not rescaled) value of channel c at linear voxel index.
  double StoredValue(int64_t index, int c = 0) const {
    const size_t off = (static_cast<size_t>(index) * channels + c) * VoxelTypeBytes(type);
    switch (type) {
      case VoxelType::kU8:
        return data[off];
      case VoxelType::kU16: {
        uint16_t v;
        std::memcpy(&v, &data[off], 2);
        return v;
      }
      case VoxelType::kI16: {
        int16_t v;
        std::memcpy(&v, &data[off], 2);
        return v;
      }
      case VoxelType::kF32: {
        float v;
        std::memcpy(&v, &data[off], 4);
        return v;
      }
    }
    return 0.0;
  }
  double DataValue(int64_t index, int c = 0) const {
    return StoredValue(index, c) * rescale_slope + rescale_intercept;
  }
};

// The volume's index → world affine: its orientation, or IndexAffine(spacing) without one.
Affine WorldAffine(const Volume& v);

// Gives v the affine `m` from `source` (CheckAffine naming v.source); the spacing becomes its
// column lengths.
void SetOrientation(Volume& v, const Affine& m, OrientationSource source);

// One volume of a 4-D file holding `volumes` of `volume_bytes` each (`axis` says where the file
// counts them, e.g. "dim[4..7]"): checks `index` (zc::Error naming --volume-index, `where` and
// the count) and the total size, adds a notice to v when there are several, and returns the
// byte offset of volume `index` from the first.
uint64_t PickVolume(Volume& v, int64_t index, int64_t volumes, uint64_t volume_bytes,
                    const std::string& where, const std::string& axis);

// Where one volume of v's grid lies in a file's data: its byte size (v.dims × `sample_bytes` ×
// v.channels, checked by CheckDims naming v.source) and the offset of volume `index` of
// `volumes` from the first (PickVolume, with `where` and `axis`).
struct VolumeSlot {
  uint64_t bytes = 0, offset = 0;
};
VolumeSlot LocateVolume(Volume& v, size_t sample_bytes, int64_t index, int64_t volumes,
                        const std::string& where, const std::string& axis);

// Throws zc::Error naming `source` when dims are non-positive or the byte size of
// dims × bytes_per_voxel overflows 2^62 (or size_t).
void CheckDims(const std::array<int64_t, 3>& dims, size_t bytes_per_voxel,
               const std::string& source);

// "XxYxZ", for messages.
std::string FormatDims(const std::array<int64_t, 3>& dims);

// Throws zc::Error naming v.source when the fields disagree: dims (CheckDims), channels (1, or
// 3 with u8), spacing (positive, finite), rescale (finite, slope non-zero), orientation
// (CheckAffine, its column lengths equal to the spacing) or data size.
void CheckConsistent(const Volume& v);

// Min and max stored value over all voxels and channels.
struct ValueRange {
  double min = 0.0, max = 0.0;
};
ValueRange StoredRange(const Volume& v);

// Refuses NaN/Inf in float volumes (zc::Error naming the source and the first bad voxel).
void CheckFinite(const Volume& v);

}  // namespace zc::volume
