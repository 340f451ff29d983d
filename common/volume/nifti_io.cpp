#include "common/volume/nifti_io.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <type_traits>

#include "common/util/check.h"
#include "common/util/strings.h"
#include "common/volume/byte_stream.h"
#include "common/volume/samples.h"

namespace zc::volume {
namespace {

constexpr size_t kHeaderBytes = 348;
constexpr int32_t kNifti2HeaderBytes = 540;
constexpr uint32_t kWrittenVoxOffset = 352;  // header + the 4-byte "no extensions" flag
constexpr int kMaxDim = 32767;

// Field offsets in the NIfTI-1 header.
constexpr size_t kSizeofHdr = 0, kDim = 40, kDatatype = 70, kBitpix = 72, kPixdim = 76,
                 kVoxOffset = 108, kSclSlope = 112, kSclInter = 116, kXyztUnits = 123,
                 kDescrip = 148, kQformCode = 252, kSformCode = 254, kQuaternB = 256,
                 kQoffsetX = 268, kSrowX = 280, kMagic = 344;

enum Datatype : int {
  kDtUint8 = 2,
  kDtInt16 = 4,
  kDtInt32 = 8,
  kDtFloat32 = 16,
  kDtFloat64 = 64,
  kDtRgb24 = 128,
  kDtInt8 = 256,
  kDtUint16 = 512,
  kDtUint32 = 768,
  kDtRgba32 = 2304,
};

struct VoxelFormat {
  SampleType sample;
  int file_channels;  // samples per voxel in the file
};

std::optional<VoxelFormat> FormatOf(int datatype) {
  switch (datatype) {
    case kDtUint8:
      return VoxelFormat{SampleType::kU8, 1};
    case kDtInt16:
      return VoxelFormat{SampleType::kI16, 1};
    case kDtInt32:
      return VoxelFormat{SampleType::kI32, 1};
    case kDtFloat32:
      return VoxelFormat{SampleType::kF32, 1};
    case kDtFloat64:
      return VoxelFormat{SampleType::kF64, 1};
    case kDtRgb24:
      return VoxelFormat{SampleType::kU8, 3};
    case kDtInt8:
      return VoxelFormat{SampleType::kI8, 1};
    case kDtUint16:
      return VoxelFormat{SampleType::kU16, 1};
    case kDtUint32:
      return VoxelFormat{SampleType::kU32, 1};
    case kDtRgba32:
      return VoxelFormat{SampleType::kU8, 4};
    default:
      return std::nullopt;
  }
}

// Reads header fields in the file's byte order.
class HeaderView {
 public:
  HeaderView(const std::vector<uint8_t>& bytes, bool swap) : bytes_(bytes), swap_(swap) {}
  int16_t I16(size_t off) const { return Get<int16_t>(off); }
  int32_t I32(size_t off) const { return Get<int32_t>(off); }
  float F32(size_t off) const { return Get<float>(off); }

 private:
  template <typename T>
  T Get(size_t off) const {
    ZC_CHECK(off + sizeof(T) <= bytes_.size());
    uint8_t raw[sizeof(T)];
    std::memcpy(raw, &bytes_[off], sizeof(T));
    if (swap_) SwapBytesInPlace(raw, sizeof(T));
    T x;
    std::memcpy(&x, raw, sizeof(T));
    return x;
  }
  const std::vector<uint8_t>& bytes_;
  bool swap_;
};

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

// nifti_quatern_to_mat44 of the NIfTI-1 reference implementation.
std::array<double, 16> QformMatrix(const HeaderView& h, const std::array<double, 3>& spacing) {
  double b = h.F32(kQuaternB), c = h.F32(kQuaternB + 4), d = h.F32(kQuaternB + 8);
  double a = 1.0 - (b * b + c * c + d * d);
  if (a < 1e-7) {
    a = 1.0 / std::sqrt(b * b + c * c + d * d);
    b *= a;
    c *= a;
    d *= a;
    a = 0.0;
  } else {
    a = std::sqrt(a);
  }
  const double qfac = h.F32(kPixdim) < 0.0f ? -1.0 : 1.0;
  const double r[3][3] = {
      {a * a + b * b - c * c - d * d, 2 * (b * c - a * d), 2 * (b * d + a * c)},
      {2 * (b * c + a * d), a * a + c * c - b * b - d * d, 2 * (c * d - a * b)},
      {2 * (b * d - a * c), 2 * (c * d + a * b), a * a + d * d - c * c - b * b}};
  const double scale[3] = {spacing[0], spacing[1], qfac * spacing[2]};
  std::array<double, 16> m{};
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) m[row * 4 + col] = r[row][col] * scale[col];
    m[row * 4 + 3] = h.F32(kQoffsetX + 4 * static_cast<size_t>(row));
  }
  m[15] = 1.0;
  return m;
}

}  // namespace

Volume ReadNifti(const std::string& path) {
  const std::string where = "NIfTI '" + path + "'";
  FileSize(path);  // clear message for a missing file or a directory
  GzipInput in(path, 0);
  std::vector<uint8_t> hdr = in.ReadExactly(kHeaderBytes, "NIfTI-1 header");

  int32_t sizeof_hdr;
  std::memcpy(&sizeof_hdr, &hdr[kSizeofHdr], 4);
  int32_t swapped = sizeof_hdr;
  SwapBytesInPlace({reinterpret_cast<uint8_t*>(&swapped), 4}, 4);
  bool swap;
  if (sizeof_hdr == static_cast<int32_t>(kHeaderBytes)) {
    swap = false;
  } else if (swapped == static_cast<int32_t>(kHeaderBytes)) {
    swap = true;
  } else if (sizeof_hdr == kNifti2HeaderBytes || swapped == kNifti2HeaderBytes) {
    throw Error(where + " is NIfTI-2; only NIfTI-1 is supported");
  } else {
    throw Error(where + " is not a NIfTI-1 file: sizeof_hdr is " + std::to_string(sizeof_hdr) +
                " (expected 348)");
  }
  const HeaderView h(hdr, swap);

  const char* magic = reinterpret_cast<const char*>(&hdr[kMagic]);
  if (std::memcmp(magic, "ni1\0", 4) == 0)
    throw Error(where +
                ": magic 'ni1' means a separate .hdr/.img pair; only single-file "
                "NIfTI-1 (magic 'n+1') is supported");
  if (std::memcmp(magic, "n+1\0", 4) != 0)
    throw Error(where + ": bad magic (expected 'n+1'); not a single-file NIfTI-1 volume");

  const int ndim = h.I16(kDim);
  if (ndim < 1 || ndim > 7)
    throw Error(where + ": dim[0] = " + std::to_string(ndim) + " (expected 1 to 7)");
  std::array<int64_t, 3> dims{1, 1, 1};
  for (int a = 1; a <= ndim; ++a) {
    const int n = h.I16(kDim + 2 * static_cast<size_t>(a));
    if (n < 1)
      throw Error(where + ": dim[" + std::to_string(a) + "] = " + std::to_string(n) +
                  " must be positive");
    if (a <= 3) {
      dims[a - 1] = n;
    } else if (n != 1) {
      throw Error(where + ": dim[" + std::to_string(a) + "] = " + std::to_string(n) +
                  "; only a single 3-D volume is supported (dim[4..7] must be 1)");
    }
  }

  const int datatype = h.I16(kDatatype);
  const auto format = FormatOf(datatype);
  if (!format)
    throw Error(where + ": unsupported datatype " + std::to_string(datatype) +
                " (supported: 2 uint8, 4 int16, 512 uint16, 16 float32, 128 RGB24; converted: "
                "256 int8, 8 int32, 768 uint32, 64 float64, 2304 RGBA32)");

  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  for (int a = 0; a < 3; ++a) {
    const float p = h.F32(kPixdim + 4 * static_cast<size_t>(a + 1));
    if (a < ndim) {
      if (!std::isfinite(p) || p == 0.0f)
        throw Error(where + ": pixdim[" + std::to_string(a + 1) + "] = " + Num(p) +
                    " is not a valid voxel spacing");
      spacing[a] = std::fabs(static_cast<double>(p));
    }
  }

  const float vox_offset_f = h.F32(kVoxOffset);
  if (!std::isfinite(vox_offset_f) || vox_offset_f < static_cast<float>(kHeaderBytes) ||
      vox_offset_f != std::floor(vox_offset_f) || vox_offset_f > 1e12f)
    throw Error(where + ": vox_offset = " + Num(vox_offset_f) +
                " (expected a whole number >= 348)");
  const auto vox_offset = static_cast<uint64_t>(vox_offset_f);

  Volume v;
  v.source = path;
  v.dims = dims;
  const size_t file_voxel_bytes =
      SampleBytes(format->sample) * static_cast<size_t>(format->file_channels);
  CheckDims(dims, file_voxel_bytes, path);
  const uint64_t bytes = static_cast<uint64_t>(dims[0] * dims[1] * dims[2]) * file_voxel_bytes;

  std::vector<uint8_t> data;
  if (in.compressed()) {
    in.Skip(vox_offset - kHeaderBytes, "header extensions before vox_offset");
    data = in.ReadExactly(bytes, "voxel data");
    in.ExpectEnd();
  } else {
    data = ReadFileRange(path, vox_offset, bytes, "voxel data");
  }

  if (format->file_channels == 4) {  // RGBA32: keep RGB
    const size_t n = data.size() / 4;
    for (size_t i = 0; i < n; ++i)
      for (size_t c = 0; c < 3; ++c) data[i * 3 + c] = data[i * 4 + c];
    data.resize(n * 3);
  }
  v.channels = format->file_channels == 1 ? 1 : 3;
  const bool file_big_endian = swap ? !kHostBigEndian : kHostBigEndian;
  StoreSamples(std::move(data), format->sample, file_big_endian, v);
  v.spacing = spacing;

  const float slope = h.F32(kSclSlope), inter = h.F32(kSclInter);
  if (v.channels == 1 && std::isfinite(slope) && slope != 0.0f) {
    v.rescale_slope = slope;
    v.rescale_intercept = std::isfinite(inter) ? inter : 0.0;
  }

  if (h.I16(kSformCode) > 0) {
    for (int row = 0; row < 3; ++row)
      for (int col = 0; col < 4; ++col)
        v.orientation[row * 4 + col] =
            h.F32(kSrowX + 16 * static_cast<size_t>(row) + 4 * static_cast<size_t>(col));
    v.orientation[15] = 1.0;
    v.has_orientation = true;
  } else if (h.I16(kQformCode) > 0) {
    v.orientation = QformMatrix(h, spacing);
    v.has_orientation = true;
  }
  for (double x : v.orientation) {
    if (!std::isfinite(x)) {
      v.has_orientation = false;
      v.orientation = {};
      break;
    }
  }
  CheckFinite(v);
  return v;
}

void WriteNifti(const Volume& v, const std::string& path) {
  CheckConsistent(v);
  for (int a = 0; a < 3; ++a) {
    if (v.dims[a] > kMaxDim)
      throw Error("cannot write NIfTI '" + path + "': dimension " + std::to_string(v.dims[a]) +
                  " exceeds NIfTI-1's limit of 32767 (write .nrrd or .raw instead)");
  }
  std::vector<uint8_t> hdr(kWrittenVoxOffset, 0);
  auto put = [&](size_t off, auto x) {
    static_assert(std::is_arithmetic_v<decltype(x)>);
    std::memcpy(&hdr[off], &x, sizeof(x));
    if (kHostBigEndian) SwapBytesInPlace({&hdr[off], sizeof(x)}, sizeof(x));
  };
  put(kSizeofHdr, static_cast<int32_t>(kHeaderBytes));
  put(kDim, int16_t{3});
  for (size_t a = 0; a < 7; ++a)
    put(kDim + 2 * (a + 1), static_cast<int16_t>(a < 3 ? v.dims[a] : 1));
  int16_t datatype = kDtUint8, bitpix = 8;
  if (v.channels == 3) {
    datatype = kDtRgb24;
    bitpix = 24;
  } else {
    switch (v.type) {
      case VoxelType::kU8:
        datatype = kDtUint8;
        bitpix = 8;
        break;
      case VoxelType::kU16:
        datatype = kDtUint16;
        bitpix = 16;
        break;
      case VoxelType::kI16:
        datatype = kDtInt16;
        bitpix = 16;
        break;
      case VoxelType::kF32:
        datatype = kDtFloat32;
        bitpix = 32;
        break;
    }
  }
  put(kDatatype, datatype);
  put(kBitpix, bitpix);
  put(kPixdim, 1.0f);  // qfac
  for (size_t a = 0; a < 7; ++a)
    put(kPixdim + 4 * (a + 1), a < 3 ? static_cast<float>(v.spacing[a]) : 1.0f);
  put(kVoxOffset, static_cast<float>(kWrittenVoxOffset));
  put(kSclSlope, static_cast<float>(v.rescale_slope));
  put(kSclInter, static_cast<float>(v.rescale_intercept));
  hdr[kXyztUnits] = 2;  // NIFTI_UNITS_MM
  std::memcpy(&hdr[kDescrip], "ZeroCast", 8);
  if (v.has_orientation) {
    put(kSformCode, int16_t{2});  // NIFTI_XFORM_ALIGNED_ANAT
    for (size_t row = 0; row < 3; ++row)
      for (size_t col = 0; col < 4; ++col)
        put(kSrowX + 16 * row + 4 * col, static_cast<float>(v.orientation[row * 4 + col]));
  }
  std::memcpy(&hdr[kMagic], "n+1\0", 4);

  AtomicOutputFile file(path);
  if (EndsWith(ToLower(path), ".gz")) {
    GzipOutput gz(file, path);
    gz.Write(hdr);
    WriteSamplesLittleEndian(v, gz);
    gz.Finish();
  } else {
    file.Write(hdr);
    WriteSamplesLittleEndian(v, file);
  }
  file.Commit();
}

}  // namespace zc::volume
