#include "common/volume/nrrd_io.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <utility>

#include "common/util/check.h"
#include "common/util/strings.h"
#include "common/volume/byte_stream.h"
#include "common/volume/samples.h"

namespace zc::volume {
namespace {

namespace fs = std::filesystem;

constexpr size_t kMaxHeaderBytes = size_t{16} << 20;

struct Header {
  std::map<std::string, std::string> fields;      // lower-case field name → value
  std::map<std::string, std::string> key_values;  // "key:=value" pairs
  uint64_t data_offset = 0;                       // first byte after the blank line
  bool ended = false;                             // a blank line closed the header
};

// Reads the header line by line; `ended` tells whether a blank line (attached data) follows.
Header ReadHeader(const std::string& path, const std::string& where) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error("cannot open '" + path + "': " + std::strerror(errno));
  Header h;
  std::string line;
  uint64_t pos = 0;
  bool first = true;
  auto finish_line = [&]() {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (first) {
      first = false;
      if (line.rfind("NRRD000", 0) != 0) {
        std::fclose(f);
        throw Error(where + " is not a NRRD file (first line '" + line.substr(0, 40) +
                    "', expected 'NRRD000X')");
      }
      return true;
    }
    if (line.empty()) {
      h.ended = true;
      return false;
    }
    if (line[0] == '#') return true;
    const size_t kv = line.find(":=");
    const size_t field = line.find(": ");
    if (kv != std::string::npos && (field == std::string::npos || kv < field)) {
      h.key_values[Trim(line.substr(0, kv))] = line.substr(kv + 2);
    } else if (field != std::string::npos) {
      h.fields[ToLower(Trim(line.substr(0, field)))] = Trim(line.substr(field + 2));
    } else {
      std::fclose(f);
      throw Error(where + ": malformed header line '" + line.substr(0, 80) + "'");
    }
    return true;
  };
  int c;
  bool more = true;
  while (more && (c = std::fgetc(f)) != EOF) {
    ++pos;
    if (pos > kMaxHeaderBytes) {
      std::fclose(f);
      throw Error(where + ": header is longer than 16 MiB (no blank line before the data?)");
    }
    if (c == '\n') {
      more = finish_line();
      line.clear();
    } else {
      line.push_back(static_cast<char>(c));
    }
  }
  if (more && !line.empty()) finish_line();  // last line without a newline
  std::fclose(f);
  if (first) throw Error(where + " is empty (expected a 'NRRD000X' header)");
  h.data_offset = pos;
  return h;
}

std::optional<SampleType> ParseNrrdType(const std::string& text) {
  std::string t;
  for (const std::string& w : SplitWords(ToLower(text))) t += (t.empty() ? "" : " ") + w;
  static const std::map<std::string, SampleType> kTypes = {
      {"signed char", SampleType::kI8},
      {"int8", SampleType::kI8},
      {"int8_t", SampleType::kI8},
      {"uchar", SampleType::kU8},
      {"unsigned char", SampleType::kU8},
      {"uint8", SampleType::kU8},
      {"uint8_t", SampleType::kU8},
      {"short", SampleType::kI16},
      {"short int", SampleType::kI16},
      {"signed short", SampleType::kI16},
      {"signed short int", SampleType::kI16},
      {"int16", SampleType::kI16},
      {"int16_t", SampleType::kI16},
      {"ushort", SampleType::kU16},
      {"unsigned short", SampleType::kU16},
      {"unsigned short int", SampleType::kU16},
      {"uint16", SampleType::kU16},
      {"uint16_t", SampleType::kU16},
      {"int", SampleType::kI32},
      {"signed int", SampleType::kI32},
      {"int32", SampleType::kI32},
      {"int32_t", SampleType::kI32},
      {"uint", SampleType::kU32},
      {"unsigned int", SampleType::kU32},
      {"uint32", SampleType::kU32},
      {"uint32_t", SampleType::kU32},
      {"float", SampleType::kF32},
      {"double", SampleType::kF64},
  };
  const auto it = kTypes.find(t);
  if (it == kTypes.end()) return std::nullopt;
  return it->second;
}

// "none (1,0,0) (0,1,0)" → one entry per axis, empty for "none".
std::vector<std::vector<double>> ParseVectors(const std::string& text, const std::string& where,
                                              const std::string& field) {
  std::vector<std::vector<double>> out;
  size_t i = 0;
  while (i < text.size()) {
    if (std::isspace(static_cast<unsigned char>(text[i]))) {
      ++i;
    } else if (text.compare(i, 4, "none") == 0) {
      out.emplace_back();
      i += 4;
    } else if (text[i] == '(') {
      const size_t close = text.find(')', i);
      if (close == std::string::npos)
        throw Error(where + ": '" + field + "' has an unclosed '(' in '" + text + "'");
      std::vector<double> vec;
      for (const std::string& part : Split(text.substr(i + 1, close - i - 1), ','))
        vec.push_back(ParseDouble(part, where + ": '" + field + "'"));
      out.push_back(std::move(vec));
      i = close + 1;
    } else {
      throw Error(where + ": cannot parse '" + field + "' value '" + text + "'");
    }
  }
  return out;
}

const std::string* Find(const Header& h, const std::string& name) {
  const auto it = h.fields.find(name);
  return it == h.fields.end() ? nullptr : &it->second;
}

const std::string& Require(const Header& h, const std::string& name, const std::string& where) {
  const std::string* v = Find(h, name);
  if (!v) throw Error(where + ": missing required field '" + name + "'");
  return *v;
}

// Offset just past `lines` newline characters from `offset`.
uint64_t SkipLines(const std::string& path, uint64_t offset, long long lines) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error("cannot open '" + path + "': " + std::strerror(errno));
  if (::fseeko(f, static_cast<off_t>(offset), SEEK_SET) != 0) {
    std::fclose(f);
    throw Error("cannot seek in '" + path + "'");
  }
  int c;
  while (lines > 0 && (c = std::fgetc(f)) != EOF) {
    ++offset;
    if (c == '\n') --lines;
  }
  std::fclose(f);
  if (lines > 0) throw Error("'" + path + "' is truncated: it ends inside the 'line skip' lines");
  return offset;
}

// For messages: "1e+308", not all 17 digits.
std::string Short(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

std::string Fmt(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// What the type, dimension and sizes fields say: the sample type, the grid, and where the
// spatial axes and the volumes are.
struct NrrdLayout {
  SampleType sample = SampleType::kU8;
  std::string type_text;
  long long dimension = 3;
  bool rgb = false;       // 4-D with a first axis of 3 uchar
  int first_spatial = 0;  // the first spatial axis (1 after an RGB axis)
  int spatial = 3;        // spatial axes (2 for one slice)
  int64_t volumes = 1;    // the last axis of any other 4-D file
};

// Reads the type, dimension and sizes into `v` (dims, channels) and returns the layout.
NrrdLayout ReadNrrdGrid(const Header& h, const std::string& where, Volume& v) {
  NrrdLayout l;
  l.type_text = Require(h, "type", where);
  const auto sample = ParseNrrdType(l.type_text);
  if (!sample)
    throw Error(where + ": unsupported 'type' field '" + l.type_text +
                "' (expected uchar, ushort, short, float or an alias; also signed char, int, "
                "uint, double)");
  l.sample = *sample;
  l.dimension = ParseInt(Require(h, "dimension", where), where + ": 'dimension'");
  if (l.dimension < 2 || l.dimension > 4)
    throw Error(where + ": 'dimension' " + std::to_string(l.dimension) +
                " is not supported (3; 2 for one slice; 4 for RGB or several volumes)");
  const std::vector<std::string> size_words = SplitWords(Require(h, "sizes", where));
  if (static_cast<long long>(size_words.size()) != l.dimension)
    throw Error(where + ": 'sizes' has " + std::to_string(size_words.size()) +
                " values for dimension " + std::to_string(l.dimension));
  std::vector<int64_t> sizes;
  for (const std::string& w : size_words) {
    const long long n = ParseInt(w, where + ": 'sizes'");
    if (n <= 0) throw Error(where + ": 'sizes' values must be positive, got '" + w + "'");
    sizes.push_back(n);
  }
  l.rgb = l.dimension == 4 && sizes[0] == 3;
  if (l.rgb && l.sample != SampleType::kU8)
    throw Error(where +
                ": a 4-D NRRD with a first axis of size 3 is RGB, which must be uchar (got '" +
                l.type_text + "')");
  l.first_spatial = l.rgb ? 1 : 0;
  l.volumes = l.dimension == 4 && !l.rgb ? sizes[3] : 1;
  l.spatial = std::min(3, static_cast<int>(l.dimension) - l.first_spatial);
  if (l.rgb) v.channels = 3;
  for (int a = 0; a < 3; ++a) {
    const size_t axis = static_cast<size_t>(l.first_spatial + a);
    v.dims[a] = axis < sizes.size() ? sizes[axis] : 1;
  }
  return l;
}

// "space directions" (with "space" and "space origin"): the spacing from each vector's length
// and, for three 3-vectors, the orientation in RAS.
void ReadSpaceDirections(const Header& h, const std::string& dirs, const NrrdLayout& l,
                         const std::string& where, Volume& v) {
  const auto vecs = ParseVectors(dirs, where, "space directions");
  if (static_cast<long long>(vecs.size()) != l.dimension)
    throw Error(where + ": 'space directions' has " + std::to_string(vecs.size()) +
                " entries for dimension " + std::to_string(l.dimension));
  bool all3 = true;
  for (int a = 0; a < l.spatial; ++a) {
    const auto& vec = vecs[static_cast<size_t>(l.first_spatial + a)];
    double norm2 = 0.0, largest = 0.0;
    for (double x : vec) {
      norm2 += x * x;
      largest = std::max(largest, std::fabs(x));
    }
    if (std::isinf(norm2) && std::isfinite(largest))  // its length would overflow
      throw Error(where + ": 'space directions' vector of axis " +
                  std::to_string(l.first_spatial + a) + " gives a spacing " + Short(largest) +
                  " or more, outside " + Short(kMinSpacing) + ".." + Short(kMaxSpacing) + " mm");
    if (vec.empty() || !(norm2 > 0.0) || !std::isfinite(norm2))
      throw Error(where + ": 'space directions' vector of axis " +
                  std::to_string(l.first_spatial + a) + " must be non-zero");
    v.spacing[a] = std::sqrt(norm2);
    all3 = all3 && vec.size() == 3;
  }
  if (!all3 || l.spatial != 3) return;
  std::array<double, 3> origin{0.0, 0.0, 0.0};
  if (const std::string* o = Find(h, "space origin")) {
    const auto ov = ParseVectors(*o, where, "space origin");
    if (ov.size() != 1 || ov[0].size() != 3)
      throw Error(where + ": 'space origin' must be one (x,y,z) vector, got '" + *o + "'");
    for (int r = 0; r < 3; ++r) origin[r] = ov[0][r];
  }
  const std::string space_text = Find(h, "space") ? *Find(h, "space") : "";
  const std::string space = ToLower(space_text);
  Affine m{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      m[static_cast<size_t>(r * 4 + c)] = vecs[static_cast<size_t>(l.first_spatial + c)][r];
    m[static_cast<size_t>(r * 4 + 3)] = origin[r];
  }
  m[15] = 1.0;
  if (space == "left-posterior-superior" || space == "lps" || space == "scanner-xyz") {
    m = LpsToRas(m);
  } else if (space == "left-anterior-superior" || space == "las") {
    for (int c = 0; c < 4; ++c) m[static_cast<size_t>(c)] = -m[static_cast<size_t>(c)];
  } else if (space != "right-anterior-superior" && space != "ras") {
    v.notices.push_back("'" + v.source + "': space '" + space_text +
                        "' is not a patient space; its x, y, z are taken as R, A, S");
  }
  SetOrientation(v, m, OrientationSource::kNrrdSpace);
}

// The spacing (and orientation) from "space directions", else "spacings" (nan = unknown = 1).
void ReadNrrdGeometry(const Header& h, const NrrdLayout& l, const std::string& where, Volume& v) {
  if (const std::string* dirs = Find(h, "space directions")) {
    ReadSpaceDirections(h, *dirs, l, where, v);
    return;
  }
  const std::string* sp = Find(h, "spacings");
  if (!sp) return;
  const std::vector<std::string> words = SplitWords(*sp);
  if (static_cast<long long>(words.size()) != l.dimension)
    throw Error(where + ": 'spacings' has " + std::to_string(words.size()) +
                " values for dimension " + std::to_string(l.dimension));
  for (int a = 0; a < l.spatial; ++a) {
    const std::string& w = words[static_cast<size_t>(l.first_spatial + a)];
    if (ToLower(w) == "nan") continue;  // unknown: keep 1
    const double s = std::fabs(ParseDouble(w, where + ": 'spacings'"));
    if (s == 0.0) throw Error(where + ": 'spacings' value '" + w + "' must be non-zero");
    v.spacing[a] = s;
  }
}

bool NrrdBigEndian(const Header& h, const std::string& where) {
  const std::string* e = Find(h, "endian");
  if (!e) return false;
  const std::string el = ToLower(*e);
  if (el != "big" && el != "little")
    throw Error(where + ": 'endian' must be little or big, got '" + *e + "'");
  return el == "big";
}

// The file holding the voxels ("data file", relative to the header's folder, or the header's
// own) and the offset its "line skip" lines lead to.
std::pair<std::string, uint64_t> LocateNrrdData(const Header& h, const std::string& path,
                                                const std::string& where) {
  std::string data_path = path;
  uint64_t offset = h.data_offset;
  const std::string* data_file = Find(h, "data file");
  if (!data_file) data_file = Find(h, "datafile");
  if (data_file) {
    const std::vector<std::string> words = SplitWords(*data_file);
    if (words.size() != 1 || words[0] == "LIST")
      throw Error(where + ": multi-file data ('data file: " + *data_file + "') is not supported");
    fs::path p(words[0]);
    if (p.is_relative()) p = fs::path(path).parent_path() / p;
    data_path = p.string();
    offset = 0;
    FileSize(data_path);
  } else if (!h.ended) {
    throw Error(where + ": no blank line ends the header and there is no 'data file' field");
  }
  if (const std::string* ls = Find(h, "line skip")) {
    const long long lines = ParseInt(*ls, where + ": 'line skip'");
    if (lines < 0) throw Error(where + ": 'line skip' must be >= 0, got " + *ls);
    offset = SkipLines(data_path, offset, lines);
  }
  return {data_path, offset};
}

// The `bytes` of volume `volume_index` (which starts `skip_volumes` bytes into the data), raw
// or gzip, after "byte skip" (-1 for raw: the data ends the file).
std::vector<uint8_t> ReadNrrdVoxels(const Header& h, const NrrdLayout& l, const std::string& path,
                                    const std::string& where, uint64_t bytes, uint64_t skip_volumes,
                                    int64_t volume_index) {
  const std::string encoding = ToLower(Require(h, "encoding", where));
  const bool gzip = encoding == "gzip" || encoding == "gz";
  if (!gzip && encoding != "raw")
    throw Error(where + ": 'encoding' '" + encoding + "' is not supported (raw or gzip)");
  auto [data_path, offset] = LocateNrrdData(h, path, where);
  long long byte_skip = 0;
  if (const std::string* bs = Find(h, "byte skip")) {
    byte_skip = ParseInt(*bs, where + ": 'byte skip'");
    if (byte_skip < -1) throw Error(where + ": 'byte skip' must be >= -1, got " + *bs);
  }
  const uint64_t all_volumes = bytes * static_cast<uint64_t>(l.volumes);
  if (!gzip) {
    if (byte_skip == -1) {
      const uint64_t size = FileSize(data_path);
      if (size < offset + all_volumes)
        throw Error("'" + data_path + "' is truncated: expected " + std::to_string(bytes) +
                    " bytes of voxel data, the file has " +
                    std::to_string(size > offset ? size - offset : 0) + " after the header");
      offset = size - all_volumes;
    } else {
      offset += static_cast<uint64_t>(byte_skip);
    }
    return ReadFileRange(data_path, offset + skip_volumes, bytes, "voxel data");
  }
  if (byte_skip == -1) throw Error(where + ": 'byte skip: -1' is only valid with raw encoding");
  GzipInput in(data_path, offset);
  if (!in.compressed())
    throw Error(where + ": encoding is gzip but the data in '" + data_path +
                "' is not gzip-compressed");
  in.Skip(static_cast<uint64_t>(byte_skip) + skip_volumes, "'byte skip' bytes");
  std::vector<uint8_t> data = in.ReadExactly(bytes, "voxel data");
  if (volume_index == l.volumes - 1) in.ExpectEnd();
  return data;
}

// The rescale kept in the key/value pairs "rescale_slope:=" and "rescale_intercept:=".
void ReadNrrdRescale(const Header& h, const std::string& where, Volume& v) {
  for (const char* key : {"rescale_slope", "rescale_intercept"}) {
    const auto it = h.key_values.find(key);
    if (it == h.key_values.end()) continue;
    const double x = ParseDouble(it->second, where + ": '" + key + "'");
    (std::strcmp(key, "rescale_slope") == 0 ? v.rescale_slope : v.rescale_intercept) = x;
  }
  if (v.rescale_slope == 0.0) throw Error(where + ": 'rescale_slope' must not be 0");
}

}  // namespace

Volume ReadNrrd(const std::string& path, int64_t volume_index) {
  const std::string where = "NRRD '" + path + "'";
  FileSize(path);
  const Header h = ReadHeader(path, where);
  Volume v;
  v.source = path;
  const NrrdLayout l = ReadNrrdGrid(h, where, v);
  const VolumeSlot slot =
      LocateVolume(v, SampleBytes(l.sample), volume_index, l.volumes, where, "its fourth axis");
  ReadNrrdGeometry(h, l, where, v);
  const bool big_endian = NrrdBigEndian(h, where);
  std::vector<uint8_t> data =
      ReadNrrdVoxels(h, l, path, where, slot.bytes, slot.offset, volume_index);
  StoreSamples(std::move(data), l.sample, big_endian, v);
  ReadNrrdRescale(h, where, v);
  CheckFinite(v);
  return v;
}

void WriteNrrd(const Volume& v, const std::string& path) {
  CheckConsistent(v);
  const bool rgb = v.channels == 3;
  std::string h =
      "NRRD0004\n# Complete NRRD file format specification at:\n"
      "# http://teem.sourceforge.net/nrrd/format.html\n";
  switch (v.type) {
    case VoxelType::kU8:
      h += "type: uint8\n";
      break;
    case VoxelType::kU16:
      h += "type: uint16\n";
      break;
    case VoxelType::kI16:
      h += "type: int16\n";
      break;
    case VoxelType::kF32:
      h += "type: float\n";
      break;
  }
  h += std::string("dimension: ") + (rgb ? "4" : "3") + "\n";
  h += std::string("sizes: ") + (rgb ? "3 " : "") + std::to_string(v.dims[0]) + " " +
       std::to_string(v.dims[1]) + " " + std::to_string(v.dims[2]) + "\n";
  h += std::string("kinds: ") + (rgb ? "RGB-color " : "") + "domain domain domain\n";
  // Space directions carry the spacing too, so each is the orientation's axis direction scaled
  // to the grid spacing (the grid is authoritative when the two disagree).
  std::array<double, 3> norms{};
  bool directions = v.has_orientation;
  for (int c = 0; c < 3; ++c) {
    const double* m = v.orientation.data();
    norms[c] = std::sqrt(m[c] * m[c] + m[4 + c] * m[4 + c] + m[8 + c] * m[8 + c]);
    directions = directions && norms[c] > 0.0 && std::isfinite(norms[c]);
  }
  if (directions) {
    h += "space: right-anterior-superior\nspace directions:";
    if (rgb) h += " none";
    for (int c = 0; c < 3; ++c) {
      const double k = v.spacing[c] / norms[c];
      h += " (" + Fmt(v.orientation[c] * k) + "," + Fmt(v.orientation[4 + c] * k) + "," +
           Fmt(v.orientation[8 + c] * k) + ")";
    }
    h += "\nspace origin: (" + Fmt(v.orientation[3]) + "," + Fmt(v.orientation[7]) + "," +
         Fmt(v.orientation[11]) + ")\n";
  } else {
    h += std::string("spacings: ") + (rgb ? "nan " : "") + Fmt(v.spacing[0]) + " " +
         Fmt(v.spacing[1]) + " " + Fmt(v.spacing[2]) + "\n";
  }
  if (VoxelTypeBytes(v.type) > 1) h += "endian: little\n";
  h += "encoding: raw\n";
  if (v.rescale_slope != 1.0 || v.rescale_intercept != 0.0)
    h += "rescale_slope:=" + Fmt(v.rescale_slope) +
         "\nrescale_intercept:=" + Fmt(v.rescale_intercept) + "\n";
  h += "\n";

  AtomicOutputFile out(path);
  out.Write({reinterpret_cast<const uint8_t*>(h.data()), h.size()});
  WriteSamplesLittleEndian(v, out);
  out.Commit();
}

}  // namespace zc::volume
