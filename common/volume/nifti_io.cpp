#include "common/volume/nifti_io.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <type_traits>

#include "common/util/check.h"
#include "common/util/strings.h"
#include "common/volume/byte_stream.h"
#include "common/volume/samples.h"

#include <nifti2_io.h>

namespace zc::volume {
namespace {

constexpr size_t kHeaderBytes = 348;
constexpr int32_t kNifti2HeaderBytes = 540;
constexpr uint32_t kWrittenVoxOffset = 352;  // header + the 4-byte "no extensions" flag
constexpr int kMaxDim = 32767;
constexpr int kNiftiMsbFirst =
    2;  // nifti_image::byteorder of big-endian files (nifti_clib MSB_FIRST)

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

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

// The fields of a NIfTI-1, NIfTI-2 or Analyze header this reader checks, in native units.
struct RawHeader {
  int version = 1;  // 0 Analyze 7.5, 1 NIfTI-1, 2 NIfTI-2
  std::array<int64_t, 8> dim{};
  int datatype = 0;
  int bitpix = 0;
  std::array<double, 8> pixdim{};
  double vox_offset = 0;
  bool pair = false;  // header and image in two files (.hdr/.img)
};

struct NiftiImageDeleter {
  void operator()(nifti_image* nim) const { nifti_image_free(nim); }
};

template <typename H>
RawHeader FieldsOf(const H& h, int version) {
  RawHeader r;
  r.version = version;
  for (int i = 0; i < 8; ++i) {
    r.dim[i] = h.dim[i];
    r.pixdim[i] = h.pixdim[i];
  }
  r.datatype = h.datatype;
  r.bitpix = h.bitpix;
  r.vox_offset = static_cast<double>(h.vox_offset);
  return r;
}

int32_t Int32At(const uint8_t* bytes, bool swapped) {
  int32_t v;
  std::memcpy(&v, bytes, 4);
  if (swapped) SwapBytesInPlace({reinterpret_cast<uint8_t*>(&v), 4}, 4);
  return v;
}

// A single file's header extensions (nifti1.h: the flag byte after the header is 1, then
// extensions of `esize` bytes each, a multiple of 16) lie between the header and vox_offset:
// walks them from `in`, placed just after the flag, and refuses a vox_offset inside them, whose
// voxels would be extension bytes.
void CheckExtensionsEndBeforeVoxels(GzipInput& in, uint64_t first, double vox_offset, bool swapped,
                                    const std::string& where) {
  uint64_t at = first;
  while (static_cast<double>(at) < vox_offset) {
    uint8_t field[8];
    if (in.Read(field, sizeof field) != sizeof field)
      throw Error(where + ": header extension at byte " + std::to_string(at) +
                  " truncated (vox_offset = " + Num(vox_offset) + ")");
    const int32_t esize = Int32At(field, swapped);
    if (esize < 16 || esize % 16 != 0)
      throw Error(where + ": header extension at byte " + std::to_string(at) + " has esize " +
                  std::to_string(esize) + " (expected a positive multiple of 16)");
    in.Skip(static_cast<uint64_t>(esize) - sizeof field, "header extension");
    at += static_cast<uint64_t>(esize);
  }
  if (static_cast<double>(at) > vox_offset)
    throw Error(where + ": vox_offset = " + Num(vox_offset) +
                " lies inside the header extensions, which end at byte " + std::to_string(at) +
                " (the extension flag after the header is set)");
}

// Reads and checks the header: every field this reader relies on, named when it is bad.
RawHeader ReadRawHeader(const std::string& path, const std::string& where) {
  // The first bytes tell NIfTI-1 / Analyze (348) from NIfTI-2 (540) in either byte order, for
  // messages nifti_clib does not give.
  const char* header_name = nifti_findhdrname(path.c_str());
  const std::string header_path = header_name ? header_name : path;
  std::free(const_cast<char*>(header_name));
  GzipInput in(header_path, 0);
  std::vector<uint8_t> first = in.ReadExactly(kHeaderBytes, "NIfTI-1 header");
  int32_t sizeof_hdr, swapped;
  std::memcpy(&sizeof_hdr, first.data(), 4);
  swapped = sizeof_hdr;
  SwapBytesInPlace({reinterpret_cast<uint8_t*>(&swapped), 4}, 4);
  const bool n1 = sizeof_hdr == static_cast<int32_t>(kHeaderBytes) ||
                  swapped == static_cast<int32_t>(kHeaderBytes);
  const bool n2 = sizeof_hdr == kNifti2HeaderBytes || swapped == kNifti2HeaderBytes;
  if (!n1 && !n2)
    throw Error(where + " is not a NIfTI-1, NIfTI-2 or Analyze file: sizeof_hdr is " +
                std::to_string(sizeof_hdr) + " (expected 348 or 540)");
  if (n1) {
    const char* magic = reinterpret_cast<const char*>(&first[kMagic]);
    const bool single = std::memcmp(magic, "n+1\0", 4) == 0;
    const bool pair = std::memcmp(magic, "ni1\0", 4) == 0;
    const bool lower = EndsWith(ToLower(path), ".nii") || EndsWith(ToLower(path), ".nii.gz");
    if (!single && !pair && lower)
      throw Error(where + ": bad magic (expected 'n+1'); not a single-file NIfTI-1 volume");
    if (pair && lower)
      throw Error(where +
                  ": magic 'ni1' means a separate .hdr/.img pair; name the .hdr (or .img) "
                  "file");
  } else {
    in.ReadExactly(kNifti2HeaderBytes - kHeaderBytes, "NIfTI-2 header");
  }
  const bool swapped_header =
      sizeof_hdr != static_cast<int32_t>(n1 ? kHeaderBytes : kNifti2HeaderBytes);
  // The 4 bytes after the header: their first is 1 when extensions follow. A file whose voxels
  // start right after the header may hold fewer.
  std::array<uint8_t, 4> extender{};
  const bool has_extender = in.Read(extender.data(), extender.size()) == extender.size();
  int version = -1;
  void* raw = nifti_read_header(path.c_str(), &version, 0);
  if (!raw) throw Error(where + ": nifti_clib cannot read the header (corrupt or truncated)");
  if (swapped_header)
    swap_nifti_header(raw, version);  // nifti_read_header leaves the file's byte order
  RawHeader r;
  if (version == 2) {
    r = FieldsOf(*static_cast<nifti_2_header*>(raw), 2);
    r.pair = std::memcmp(static_cast<nifti_2_header*>(raw)->magic, "ni2", 3) == 0;
  } else {
    const auto* h1 = static_cast<nifti_1_header*>(raw);
    r = FieldsOf(*h1, version == 0 ? 0 : 1);
    r.pair = version == 0 || std::memcmp(h1->magic, "ni1", 3) == 0;
  }
  std::free(raw);

  const int64_t ndim = r.dim[0];
  if (ndim < 1 || ndim > 7)
    throw Error(where + ": dim[0] = " + std::to_string(ndim) + " (expected 1 to 7)");
  for (int a = 1; a <= ndim; ++a)
    if (r.dim[a] < 1)
      throw Error(where + ": dim[" + std::to_string(a) + "] = " + std::to_string(r.dim[a]) +
                  " must be positive");
  for (int a = static_cast<int>(ndim) + 1; a < 8; ++a) r.dim[a] = 1;
  if (!FormatOf(r.datatype))
    throw Error(where + ": unsupported datatype " + std::to_string(r.datatype) +
                " (supported: 2 uint8, 4 int16, 512 uint16, 16 float32, 128 RGB24; converted: "
                "256 int8, 8 int32, 768 uint32, 64 float64, 2304 RGBA32)");
  const auto format = *FormatOf(r.datatype);
  const int expected_bitpix =
      static_cast<int>(8 * SampleBytes(format.sample)) * format.file_channels;
  if (r.bitpix != expected_bitpix)
    throw Error(where + ": bitpix = " + std::to_string(r.bitpix) + " does not match datatype " +
                std::to_string(r.datatype) + " (expected " + std::to_string(expected_bitpix) + ")");
  for (int a = 1; a <= 3 && a <= ndim; ++a) {
    const double p = r.pixdim[a];
    if (!std::isfinite(p) || p == 0.0)
      throw Error(where + ": pixdim[" + std::to_string(a) + "] = " + Num(p) +
                  " is not a valid voxel spacing");
  }
  const double min_offset = r.pair ? 0.0 : (r.version == 2 ? kNifti2HeaderBytes : kHeaderBytes);
  if (!std::isfinite(r.vox_offset) || r.vox_offset < min_offset ||
      r.vox_offset != std::floor(r.vox_offset) || r.vox_offset > 1e12)
    throw Error(where + ": vox_offset = " + Num(r.vox_offset) +
                " (expected a whole number >= " + Num(min_offset) + ")");
  if (!r.pair && has_extender && extender[0] == 1)
    CheckExtensionsEndBeforeVoxels(in, static_cast<uint64_t>(min_offset) + extender.size(),
                                   r.vox_offset, swapped_header, where);
  return r;
}

Affine FromDmat44(const nifti_dmat44& m) {
  Affine a{};
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) a[static_cast<size_t>(row * 4 + col)] = m.m[row][col];
  return a;
}

}  // namespace

Volume ReadNifti(const std::string& path, int64_t volume_index) {
  const std::string where = "NIfTI '" + path + "'";
  FileSize(path);  // clear message for a missing file or a directory
  nifti_set_debug_level(0);
  const RawHeader r = ReadRawHeader(path, where);
  std::unique_ptr<nifti_image, NiftiImageDeleter> nim(nifti_image_read(path.c_str(), 0));
  if (!nim) throw Error(where + ": nifti_clib refused the header");
  const auto format = *FormatOf(r.datatype);

  std::array<int64_t, 3> dims{r.dim[1], r.dim[2], r.dim[3]};
  const size_t file_voxel_bytes =
      SampleBytes(format.sample) * static_cast<size_t>(format.file_channels);
  CheckDims(dims, file_voxel_bytes, path);
  int64_t volumes = 1;
  for (int a = 4; a < 8; ++a) {
    if (r.dim[a] > (int64_t{1} << 40) / volumes)
      throw Error(where + ": dim[4..7] = " + std::to_string(r.dim[a]) + " overflow");
    volumes *= r.dim[a];
  }

  Volume v;
  v.source = path;
  v.dims = dims;
  const uint64_t bytes = static_cast<uint64_t>(dims[0] * dims[1] * dims[2]) * file_voxel_bytes;
  const uint64_t offset = static_cast<uint64_t>(r.vox_offset) +
                          PickVolume(v, volume_index, volumes, bytes, where, "dim[4..7]");
  const std::string image_path = nim->iname ? nim->iname : path;

  std::vector<uint8_t> data;
  GzipInput in(image_path, 0);
  if (in.compressed()) {
    in.Skip(offset, "header extensions before vox_offset");
    data = in.ReadExactly(bytes, "voxel data");
    if (volume_index == volumes - 1) in.ExpectEnd();
  } else {
    data = ReadFileRange(image_path, offset, bytes, "voxel data");
  }

  if (format.file_channels == 4) {  // RGBA32: keep RGB
    const size_t n = data.size() / 4;
    for (size_t i = 0; i < n; ++i)
      for (size_t c = 0; c < 3; ++c) data[i * 3 + c] = data[i * 4 + c];
    data.resize(n * 3);
    v.notices.push_back("'" + path + "': RGBA32 read as RGB (alpha dropped)");
  }
  v.channels = format.file_channels == 1 ? 1 : 3;
  StoreSamples(std::move(data), format.sample, nim->byteorder == kNiftiMsbFirst, v);
  for (int a = 0; a < 3; ++a) v.spacing[a] = std::fabs(r.pixdim[a + 1]);

  const double slope = nim->scl_slope, inter = nim->scl_inter;
  if (v.channels == 1 && std::isfinite(slope) && slope != 0.0) {
    v.rescale_slope = slope;
    v.rescale_intercept = std::isfinite(inter) ? inter : 0.0;
  }

  if (r.version != 0 && nim->sform_code > 0) {
    SetOrientation(v, FromDmat44(nim->sto_xyz), OrientationSource::kSform);
  } else if (r.version != 0 && nim->qform_code > 0) {
    SetOrientation(v, FromDmat44(nim->qto_xyz), OrientationSource::kQform);
  } else {
    // nifti_clib's method 1 (neither transform): x = pixdim · index.
    SetOrientation(v, FromDmat44(nim->qto_xyz), OrientationSource::kPixdim);
    v.notices.push_back(
        "'" + path + "' has " +
        (r.version == 0 ? std::string("an Analyze header (no orientation)")
                        : std::string("neither an sform nor a qform (both codes 0)")) +
        ": its index axes are taken as R, A, S with the pixdim spacing, so left and right may "
        "be swapped");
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
