#include "common/volume/dicom_series.h"

#include <gdcmDataSet.h>
#include <gdcmImageReader.h>
#include <gdcmPhotometricInterpretation.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <optional>

#include "common/util/check.h"
#include "common/util/strings.h"

namespace zc::volume {
namespace {

namespace fs = std::filesystem;

using Vec3 = std::array<double, 3>;

struct SliceInfo {
  std::string path;
  std::string series_uid;
  std::optional<Vec3> position;              // ImagePositionPatient
  std::optional<std::array<double, 6>> iop;  // ImageOrientationPatient
  double instance = 0.0;
  double slope = 1.0, intercept = 0.0;
  double sx = 1.0, sy = 1.0;
  std::optional<double> between, thickness;
  double key = 0.0;  // position along the slice normal
};

struct PixelLayout {
  unsigned cols = 0, rows = 0, frames = 1, samples = 1;
  unsigned bits_allocated = 0, bits_stored = 0, high_bit = 0, signed_repr = 0;
  std::string photometric;
  bool operator==(const PixelLayout&) const = default;
};

std::string Describe(const PixelLayout& p) {
  return std::to_string(p.cols) + "x" + std::to_string(p.rows) + ", " + std::to_string(p.samples) +
         " sample(s) of " + std::to_string(p.bits_allocated) + " bits (" +
         std::to_string(p.bits_stored) + " stored, " + (p.signed_repr ? "signed" : "unsigned") +
         "), " + p.photometric;
}

std::optional<std::string> TagString(const gdcm::DataSet& ds, uint16_t group, uint16_t element) {
  const gdcm::Tag tag(group, element);
  if (!ds.FindDataElement(tag)) return std::nullopt;
  const gdcm::DataElement& de = ds.GetDataElement(tag);
  const gdcm::ByteValue* bv = de.GetByteValue();
  if (!bv || bv->GetLength() == 0) return std::nullopt;
  std::string s(bv->GetPointer(), bv->GetLength());
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return Trim(s);
}

// A decimal-string tag's numbers; nullopt when absent, an error naming the tag when malformed.
std::optional<std::vector<double>> TagNumbers(const gdcm::DataSet& ds, uint16_t group,
                                              uint16_t element, size_t count,
                                              const std::string& path, const char* name) {
  const auto s = TagString(ds, group, element);
  if (!s || s->empty()) return std::nullopt;
  const auto parts = Split(*s, '\\');
  if (parts.size() < count)
    throw Error("DICOM '" + path + "': " + name + " has " + std::to_string(parts.size()) +
                " values, expected " + std::to_string(count) + " ('" + *s + "')");
  std::vector<double> out;
  for (size_t i = 0; i < count; ++i)
    out.push_back(ParseDouble(parts[i], "DICOM '" + path + "': " + name));
  return out;
}

Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double Dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

bool Near(double a, double b, double rel) {
  return std::fabs(a - b) <= rel * std::max({1.0, std::fabs(a), std::fabs(b)});
}

std::vector<std::string> ListDicomFiles(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code ec2;
    if (name.empty() || name[0] == '.' || ToLower(name) == "dicomdir" || !it->is_regular_file(ec2))
      continue;
    if (IsDicomFile(it->path().string())) files.push_back(it->path().string());
  }
  if (ec) throw Error("cannot list directory '" + dir + "': " + ec.message());
  std::sort(files.begin(), files.end(),
            [](const std::string& a, const std::string& b) { return NaturalLess(a, b); });
  return files;
}

// Converts one file's decoded pixels into the volume's samples at `dst`.
void ConvertPixels(const std::vector<char>& raw, const PixelLayout& p, VoxelType type,
                   uint8_t* dst) {
  const size_t pixels = static_cast<size_t>(p.cols) * p.rows * p.frames;
  if (p.samples == 3) {  // RGB, raw is interleaved (planar configuration already resolved)
    std::memcpy(dst, raw.data(), pixels * 3);
    return;
  }
  const unsigned shift = p.high_bit + 1 >= p.bits_stored ? p.high_bit + 1 - p.bits_stored : 0;
  const bool masked = p.bits_stored < p.bits_allocated;
  const uint32_t mask = (p.bits_stored >= 32) ? 0xffffffffu : ((1u << p.bits_stored) - 1u);
  // BitsStored < BitsAllocated: keep the stored bits (high bits may hold overlays), sign-extend.
  auto fix = [&](uint32_t x) -> int32_t {
    x = (x >> shift) & mask;
    if (p.signed_repr && (x & (1u << (p.bits_stored - 1))))
      return static_cast<int32_t>(x) - static_cast<int32_t>(1u << p.bits_stored);
    return static_cast<int32_t>(x);
  };
  for (size_t i = 0; i < pixels; ++i) {
    int32_t value;
    if (p.bits_allocated == 8) {
      const auto b = static_cast<uint8_t>(raw[i]);
      value = masked ? fix(b) : (p.signed_repr ? static_cast<int32_t>(static_cast<int8_t>(b)) : b);
    } else {
      uint16_t w;
      std::memcpy(&w, &raw[2 * i], 2);
      value = masked ? fix(w) : (p.signed_repr ? static_cast<int32_t>(static_cast<int16_t>(w)) : w);
    }
    switch (type) {
      case VoxelType::kU8:
        dst[i] = static_cast<uint8_t>(value);
        break;
      case VoxelType::kU16: {
        const auto x = static_cast<uint16_t>(value);
        std::memcpy(dst + 2 * i, &x, 2);
        break;
      }
      case VoxelType::kI16: {
        const auto x = static_cast<int16_t>(value);
        std::memcpy(dst + 2 * i, &x, 2);
        break;
      }
      case VoxelType::kF32:
        ZC_CHECK(false);
    }
  }
}

struct DecodedFile {
  SliceInfo info;
  PixelLayout layout;
  std::vector<char> raw;
  double spacing_z = 0.0;  // GDCM's, for multi-frame files
  Vec3 origin{};           // GDCM's, for multi-frame files
  std::array<double, 6> cosines{};
};

DecodedFile ReadOne(const std::string& path) {
  DecodedFile out;
  out.info.path = path;
  gdcm::ImageReader reader;
  reader.SetFileName(path.c_str());
  bool ok = false;
  try {
    ok = reader.Read();
  } catch (const std::exception& e) {
    throw Error("cannot read DICOM '" + path + "': " + e.what());
  }
  if (!ok) throw Error("cannot read DICOM '" + path + "' (not a DICOM image, or corrupt)");
  const gdcm::Image& image = reader.GetImage();
  const gdcm::PixelFormat& pf = image.GetPixelFormat();
  PixelLayout& p = out.layout;
  p.cols = image.GetDimension(0);
  p.rows = image.GetDimension(1);
  p.frames = image.GetNumberOfDimensions() > 2 ? image.GetDimension(2) : 1;
  p.samples = pf.GetSamplesPerPixel();
  p.bits_allocated = pf.GetBitsAllocated();
  p.bits_stored = pf.GetBitsStored();
  p.high_bit = pf.GetHighBit();
  p.signed_repr = pf.GetPixelRepresentation();
  const char* pi =
      gdcm::PhotometricInterpretation::GetPIString(image.GetPhotometricInterpretation());
  p.photometric = pi ? Trim(pi) : "unknown";

  const std::string where = "DICOM '" + path + "'";
  if (p.cols == 0 || p.rows == 0 || p.frames == 0)
    throw Error(where + ": empty image (" + std::to_string(p.cols) + "x" + std::to_string(p.rows) +
                ")");
  if (p.samples == 3) {
    if (p.photometric != "RGB" || p.bits_allocated != 8)
      throw Error(where + ": colour images must be 8-bit RGB (got " + Describe(p) + ")");
  } else if (p.samples != 1) {
    throw Error(where + ": " + std::to_string(p.samples) + " samples per pixel not supported");
  } else if (p.photometric == "PALETTE COLOR") {
    throw Error(where + ": palette-colour images are not supported");
  }
  if (p.bits_allocated != 8 && p.bits_allocated != 16)
    throw Error(where + ": BitsAllocated " + std::to_string(p.bits_allocated) +
                " is not supported (8 or 16)");
  if (p.bits_stored == 0 || p.bits_stored > p.bits_allocated)
    throw Error(where + ": BitsStored " + std::to_string(p.bits_stored) + " is invalid for " +
                std::to_string(p.bits_allocated) + " bits allocated");

  const size_t expected =
      static_cast<size_t>(p.cols) * p.rows * p.frames * p.samples * (p.bits_allocated / 8);
  if (image.GetBufferLength() != expected)
    throw Error(where + ": pixel data holds " + std::to_string(image.GetBufferLength()) +
                " bytes, " + Describe(p) + " needs " + std::to_string(expected));
  out.raw.resize(expected);
  if (!image.GetBuffer(out.raw.data()))
    throw Error(where + ": cannot decode the pixel data (unsupported compression?)");
  if (p.samples == 3 && image.GetPlanarConfiguration() == 1) {
    std::vector<char> interleaved(out.raw.size());
    const size_t plane = static_cast<size_t>(p.cols) * p.rows;
    for (size_t f = 0; f < p.frames; ++f)
      for (size_t i = 0; i < plane; ++i)
        for (size_t c = 0; c < 3; ++c)
          interleaved[(f * plane + i) * 3 + c] = out.raw[f * plane * 3 + c * plane + i];
    out.raw.swap(interleaved);
  }

  const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
  SliceInfo& s = out.info;
  s.series_uid = TagString(ds, 0x0020, 0x000e).value_or("");
  if (auto ipp = TagNumbers(ds, 0x0020, 0x0032, 3, path, "ImagePositionPatient"))
    s.position = Vec3{(*ipp)[0], (*ipp)[1], (*ipp)[2]};
  if (auto iop = TagNumbers(ds, 0x0020, 0x0037, 6, path, "ImageOrientationPatient")) {
    std::array<double, 6> o{};
    std::copy(iop->begin(), iop->end(), o.begin());
    s.iop = o;
  }
  if (auto n = TagNumbers(ds, 0x0020, 0x0013, 1, path, "InstanceNumber")) s.instance = (*n)[0];
  if (auto v = TagNumbers(ds, 0x0028, 0x1053, 1, path, "RescaleSlope")) s.slope = (*v)[0];
  if (auto v = TagNumbers(ds, 0x0028, 0x1052, 1, path, "RescaleIntercept")) s.intercept = (*v)[0];
  if (s.slope == 0.0) throw Error(where + ": RescaleSlope is 0");
  const double* gdcm_spacing = image.GetSpacing();
  s.sx = gdcm_spacing[0];
  s.sy = gdcm_spacing[1];
  if (auto ps = TagNumbers(ds, 0x0028, 0x0030, 2, path, "PixelSpacing")) {
    s.sy = (*ps)[0];  // row spacing: between rows, along y
    s.sx = (*ps)[1];
  }
  if (!(s.sx > 0.0 && s.sy > 0.0))
    throw Error(where + ": PixelSpacing " + std::to_string(s.sy) + "\\" + std::to_string(s.sx) +
                " must be positive");
  if (auto v = TagNumbers(ds, 0x0018, 0x0088, 1, path, "SpacingBetweenSlices"))
    s.between = std::fabs((*v)[0]);
  if (auto v = TagNumbers(ds, 0x0018, 0x0050, 1, path, "SliceThickness"))
    s.thickness = std::fabs((*v)[0]);
  out.spacing_z = gdcm_spacing[2];
  const double* o = image.GetOrigin();
  out.origin = {o[0], o[1], o[2]};
  const double* dc = image.GetDirectionCosines();
  std::copy(dc, dc + 6, out.cosines.begin());
  return out;
}

// Index → RAS+ world from DICOM's LPS geometry.
std::array<double, 16> Orientation(const std::array<double, 6>& iop, const Vec3& sx_sy_dz,
                                   const Vec3& slice_step, const Vec3& origin) {
  std::array<double, 16> m{};
  const Vec3 row{iop[0], iop[1], iop[2]}, col{iop[3], iop[4], iop[5]};
  for (int r = 0; r < 3; ++r) {
    const double flip = r < 2 ? -1.0 : 1.0;  // LPS → RAS
    m[r * 4 + 0] = flip * row[r] * sx_sy_dz[0];
    m[r * 4 + 1] = flip * col[r] * sx_sy_dz[1];
    m[r * 4 + 2] = flip * slice_step[r];
    m[r * 4 + 3] = flip * origin[r];
  }
  m[15] = 1.0;
  return m;
}

}  // namespace

bool IsDicomFile(const std::string& path) {
  if (ToLower(fs::path(path).extension().string()) == ".dcm") return true;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  char buf[132];
  const size_t n = std::fread(buf, 1, sizeof buf, f);
  std::fclose(f);
  return n == sizeof buf && std::memcmp(buf + 128, "DICM", 4) == 0;
}

bool IsDicomDirectory(const std::string& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::error_code ec2;
    if (name.empty() || name[0] == '.' || !it->is_regular_file(ec2)) continue;
    if (IsDicomFile(it->path().string())) return true;
  }
  return false;
}

namespace {

// The first file fixes the series' voxel type, dims and data size (its bytes per slice
// returned); `file_count` > 1 means one slice per file.
size_t StartSeries(const DecodedFile& d, size_t file_count, const std::string& path,
                   const std::string& where, Volume& v) {
  if (file_count > 1 && d.layout.frames > 1)
    throw Error(where + " has " + std::to_string(d.layout.frames) +
                " frames; a series directory must hold one slice per file");
  v.channels = d.layout.samples == 3 ? 3 : 1;
  if (v.channels == 3 || (d.layout.bits_allocated == 8 && !d.layout.signed_repr))
    v.type = VoxelType::kU8;
  else if (d.layout.signed_repr)
    v.type = VoxelType::kI16;
  else
    v.type = VoxelType::kU16;
  const int64_t depth =
      file_count > 1 ? static_cast<int64_t>(file_count) : static_cast<int64_t>(d.layout.frames);
  v.dims = {d.layout.cols, d.layout.rows, depth};
  CheckDims(v.dims, v.BytesPerVoxel(), path);
  v.data.resize(v.ByteSize());
  return static_cast<size_t>(d.layout.cols) * d.layout.rows * d.layout.frames * v.BytesPerVoxel();
}

// A later slice must match the first one's layout, series, spacing, orientation and rescale.
void CheckSliceMatchesFirst(const DecodedFile& d, const DecodedFile& first,
                            const std::string& where) {
  const SliceInfo& f0 = first.info;
  const std::string& name = f0.path;
  if (!(d.layout == first.layout))
    throw Error(where + " is " + Describe(d.layout) + ", but '" + name + "' is " +
                Describe(first.layout) + "; all slices must match");
  if (!d.info.series_uid.empty() && !f0.series_uid.empty() && d.info.series_uid != f0.series_uid)
    throw Error(where + " belongs to another series (SeriesInstanceUID " + d.info.series_uid +
                ", not " + f0.series_uid + "); put each series in its own directory");
  if (!Near(d.info.sx, f0.sx, 1e-4) || !Near(d.info.sy, f0.sy, 1e-4))
    throw Error(where + ": PixelSpacing differs from '" + name + "'");
  if (d.info.iop.has_value() != f0.iop.has_value() ||
      (d.info.iop && !std::equal(d.info.iop->begin(), d.info.iop->end(), f0.iop->begin(),
                                 [](double a, double b) { return std::fabs(a - b) < 1e-4; })))
    throw Error(where + ": ImageOrientationPatient differs from '" + name + "'");
  if (!Near(d.info.slope, f0.slope, 1e-9) || !Near(d.info.intercept, f0.intercept, 1e-9))
    throw Error(where + ": RescaleSlope/Intercept " + std::to_string(d.info.slope) + "/" +
                std::to_string(d.info.intercept) + " differ from '" + name + "' (" +
                std::to_string(f0.slope) + "/" + std::to_string(f0.intercept) + ")");
}

// One file (one slice, or several frames whose geometry GDCM resolved): the slice spacing and,
// when the file says where it is, the orientation.
void PlaceSingleFile(const DecodedFile& first, const std::array<double, 6>& iop, double fallback_z,
                     Volume& v) {
  const SliceInfo& f0 = first.info;
  const bool frames = first.layout.frames > 1;
  const double z = frames && first.spacing_z > 0.0 ? first.spacing_z : fallback_z;
  v.spacing[2] = z > 0.0 ? z : 1.0;
  const double z_step = v.spacing[2];
  if (frames) {
    const auto& c = first.cosines;
    const Vec3 n = Cross({c[0], c[1], c[2]}, {c[3], c[4], c[5]});
    SetOrientation(
        v, Orientation(c, v.spacing, {n[0] * z_step, n[1] * z_step, n[2] * z_step}, first.origin),
        OrientationSource::kDicom);
  } else if (f0.position) {
    const Vec3 n = Cross({iop[0], iop[1], iop[2]}, {iop[3], iop[4], iop[5]});
    SetOrientation(
        v, Orientation(iop, v.spacing, {n[0] * z_step, n[1] * z_step, n[2] * z_step}, *f0.position),
        OrientationSource::kDicom);
  }
}

// Sorts slices by position along the normal (all have a position: evenly spaced, no two at
// one place; the spacing and orientation follow) or else by instance number. Returns the file
// index of each slot.
std::vector<size_t> OrderSlices(std::vector<SliceInfo>& infos, const std::array<double, 6>& iop,
                                double fallback_z, const std::string& path, Volume& v) {
  const SliceInfo& f0 = infos[0];
  const Vec3 normal = Cross({iop[0], iop[1], iop[2]}, {iop[3], iop[4], iop[5]});
  std::vector<size_t> order(infos.size());
  std::iota(order.begin(), order.end(), size_t{0});
  const bool all_positions =
      std::all_of(infos.begin(), infos.end(), [](const SliceInfo& s) { return s.position; });
  if (!all_positions) {
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return infos[a].instance < infos[b].instance; });
    v.spacing[2] = fallback_z > 0.0 ? fallback_z : 1.0;
    return order;
  }
  for (SliceInfo& s : infos) s.key = Dot(*s.position, normal);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return infos[a].key < infos[b].key; });
  for (size_t k = 1; k < order.size(); ++k) {
    const SliceInfo& a = infos[order[k - 1]];
    const SliceInfo& b = infos[order[k]];
    if (b.key - a.key < 1e-3)
      throw Error("DICOM series '" + path + "': '" + a.path + "' and '" + b.path +
                  "' have the same slice position (" + std::to_string(a.key) +
                  " mm along the normal); is more than one series in the directory?");
  }
  const double first_key = infos[order.front()].key, last_key = infos[order.back()].key;
  const double mean = (last_key - first_key) / static_cast<double>(order.size() - 1);
  for (size_t k = 1; k < order.size(); ++k) {
    const double gap = infos[order[k]].key - infos[order[k - 1]].key;
    if (std::fabs(gap - mean) > 0.25 * mean)
      throw Error("DICOM series '" + path +
                  "': slices are not evenly spaced: " + std::to_string(gap) + " mm between '" +
                  infos[order[k - 1]].path + "' and '" + infos[order[k]].path + "', mean " +
                  std::to_string(mean) + " mm (missing slice?)");
  }
  v.spacing[2] = mean;
  const Vec3& p0 = *infos[order.front()].position;
  const Vec3& pn = *infos[order.back()].position;
  const double steps = static_cast<double>(order.size() - 1);
  const Affine m =
      Orientation(iop, v.spacing,
                  {(pn[0] - p0[0]) / steps, (pn[1] - p0[1]) / steps, (pn[2] - p0[2]) / steps}, p0);
  if (f0.iop) {
    SetOrientation(v, m, OrientationSource::kDicom);
  } else {
    v.spacing[2] = ColumnLengths(m)[2];
  }
  return order;
}

// Puts slot order[k] at slot k, following permutation cycles with one slice of scratch.
void PermuteSlices(const std::vector<size_t>& order, size_t slice_bytes, Volume& v) {
  std::vector<uint8_t> scratch(slice_bytes);
  std::vector<bool> placed(order.size(), false);
  for (size_t start = 0; start < order.size(); ++start) {
    if (placed[start] || order[start] == start) {
      placed[start] = true;
      continue;
    }
    std::memcpy(scratch.data(), v.data.data() + start * slice_bytes, slice_bytes);
    size_t k = start;
    while (order[k] != start) {
      std::memcpy(v.data.data() + k * slice_bytes, v.data.data() + order[k] * slice_bytes,
                  slice_bytes);
      placed[k] = true;
      k = order[k];
    }
    std::memcpy(v.data.data() + k * slice_bytes, scratch.data(), slice_bytes);
    placed[k] = true;
  }
}

}  // namespace

Volume ReadDicomSeries(const std::string& path) {
  gdcm::Trace::WarningOff();
  gdcm::Trace::DebugOff();
  std::error_code ec;
  const bool is_dir = fs::is_directory(path, ec);
  if (!is_dir && !fs::is_regular_file(path, ec))
    throw Error("cannot open '" + path + "': no such file or directory");
  const std::vector<std::string> files =
      is_dir ? ListDicomFiles(path) : std::vector<std::string>{path};
  if (files.empty()) throw Error("directory '" + path + "' contains no DICOM files");

  Volume v;
  v.source = path;
  std::vector<SliceInfo> infos;
  DecodedFile first;  // its layout, geometry and slice info; its pixels are not kept
  size_t slice_bytes = 0;
  for (size_t i = 0; i < files.size(); ++i) {
    DecodedFile d = ReadOne(files[i]);
    const std::string where = "DICOM '" + files[i] + "'";
    if (i == 0) {
      slice_bytes = StartSeries(d, files.size(), path, where, v);
    } else {
      CheckSliceMatchesFirst(d, first, where);
    }
    ConvertPixels(d.raw, d.layout, v.type, v.data.data() + i * slice_bytes);
    if (i == 0) {
      first.info = d.info;
      first.layout = d.layout;
      first.spacing_z = d.spacing_z;
      first.origin = d.origin;
      first.cosines = d.cosines;
    }
    infos.push_back(std::move(d.info));
  }

  const SliceInfo& f0 = infos[0];
  v.spacing = {f0.sx, f0.sy, 1.0};
  v.rescale_slope = f0.slope;
  v.rescale_intercept = f0.intercept;
  const std::array<double, 6> iop = f0.iop.value_or(std::array<double, 6>{1, 0, 0, 0, 1, 0});
  const double fallback_z = f0.between.value_or(f0.thickness.value_or(1.0));
  if (files.size() == 1) {
    PlaceSingleFile(first, iop, fallback_z, v);
    return v;
  }
  PermuteSlices(OrderSlices(infos, iop, fallback_z, path, v), slice_bytes, v);
  return v;
}

}  // namespace zc::volume
