#include "common/volume/metaimage_io.h"

#include <zlib.h>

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

#include "common/util/check.h"
#include "common/util/strings.h"
#include "common/volume/byte_stream.h"
#include "common/volume/samples.h"

namespace zc::volume {
namespace {

namespace fs = std::filesystem;

constexpr size_t kMaxHeaderBytes = size_t{1} << 20;

struct Header {
  std::map<std::string, std::string> keys;  // lower-case key → value
  std::vector<std::string> order;           // keys as they appeared
  uint64_t data_offset = 0;                 // first byte after the ElementDataFile line
};

Header ReadHeader(const std::string& path, const std::string& where) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error("cannot open '" + path + "': " + std::strerror(errno));
  Header h;
  std::string line;
  uint64_t pos = 0;
  int c;
  bool done = false;
  while (!done && (c = std::fgetc(f)) != EOF) {
    ++pos;
    if (pos > kMaxHeaderBytes) {
      std::fclose(f);
      throw Error(where + ": header is longer than 1 MiB (no ElementDataFile line?)");
    }
    if (c != '\n') {
      line.push_back(static_cast<char>(c));
      continue;
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string t = Trim(line);
    line.clear();
    if (t.empty()) continue;
    const size_t eq = t.find('=');
    if (eq == std::string::npos) {
      std::fclose(f);
      throw Error(where + ": malformed header line '" + t.substr(0, 80) +
                  "' (expected 'Key = value')");
    }
    const std::string key = ToLower(Trim(t.substr(0, eq)));
    h.keys[key] = Trim(t.substr(eq + 1));
    h.order.push_back(key);
    if (key == "elementdatafile") done = true;
  }
  std::fclose(f);
  if (!done) {
    if (!line.empty() && ToLower(Trim(line)).rfind("elementdatafile", 0) == 0)
      throw Error(where + ": the ElementDataFile line must end with a newline");
    throw Error(where + ": no ElementDataFile line (it must end the header)");
  }
  h.data_offset = pos;
  return h;
}

const std::string* Find(const Header& h, const char* key) {
  const auto it = h.keys.find(key);
  return it == h.keys.end() ? nullptr : &it->second;
}

const std::string* FindAny(const Header& h, std::initializer_list<const char*> keys,
                           std::string* which) {
  for (const char* k : keys)
    if (const std::string* v = Find(h, k)) {
      *which = k;
      return v;
    }
  return nullptr;
}

std::vector<double> Numbers(const std::string& text, size_t count, const std::string& where,
                            const std::string& key) {
  const std::vector<std::string> w = SplitWords(text);
  if (w.size() < count)
    throw Error(where + ": '" + key + "' needs " + std::to_string(count) + " numbers, got '" +
                text + "'");
  std::vector<double> out;
  for (size_t i = 0; i < count; ++i) {
    out.push_back(ParseDouble(w[i], where + ": '" + key + "'"));
    if (!std::isfinite(out.back()))
      throw Error(where + ": '" + key + "' value '" + w[i] + "' is not finite");
  }
  return out;
}

bool Flag(const Header& h, std::initializer_list<const char*> keys, const std::string& where) {
  std::string which;
  const std::string* v = FindAny(h, keys, &which);
  if (!v) return false;
  const std::string l = ToLower(*v);
  if (l == "true" || l == "1") return true;
  if (l == "false" || l == "0") return false;
  throw Error(where + ": '" + which + "' must be True or False, got '" + *v + "'");
}

std::optional<SampleType> ElementType(const std::string& t) {
  static const std::map<std::string, SampleType> kTypes = {
      {"met_uchar", SampleType::kU8},      {"met_char", SampleType::kI8},
      {"met_ushort", SampleType::kU16},    {"met_short", SampleType::kI16},
      {"met_uint", SampleType::kU32},      {"met_int", SampleType::kI32},
      {"met_float", SampleType::kF32},     {"met_double", SampleType::kF64},
      {"met_uchar_array", SampleType::kU8}};
  const auto it = kTypes.find(ToLower(t));
  if (it == kTypes.end()) return std::nullopt;
  return it->second;
}

// Inflates a zlib (or gzip) stream of `in` and returns bytes [skip, skip + count) of its output;
// the output buffer grows as data arrives, so a header that lies cannot force a huge allocation.
std::vector<uint8_t> Inflate(const std::string& path, uint64_t offset, uint64_t compressed_bytes,
                             uint64_t skip, uint64_t count, const std::string& where) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw Error("cannot open '" + path + "': " + std::strerror(errno));
  if (::fseeko(f, static_cast<off_t>(offset), SEEK_SET) != 0) {
    std::fclose(f);
    throw Error("cannot seek in '" + path + "'");
  }
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) {
    std::fclose(f);
    throw Error(where + ": cannot start zlib");
  }
  std::vector<uint8_t> in(1 << 16), out;
  std::vector<uint8_t> scratch(1 << 16);
  uint64_t produced = 0, read_total = 0;
  bool ended = false;
  std::string failure;
  while (!ended && produced < skip + count) {
    if (zs.avail_in == 0) {
      size_t want = in.size();
      if (compressed_bytes > 0)
        want = static_cast<size_t>(std::min<uint64_t>(want, compressed_bytes - read_total));
      const size_t n = want ? std::fread(in.data(), 1, want, f) : 0;
      if (n == 0) break;
      read_total += n;
      zs.next_in = in.data();
      zs.avail_in = static_cast<uInt>(n);
    }
    const uint64_t want_out = skip + count - produced;
    uint8_t* dst;
    size_t room;
    if (produced < skip) {
      dst = scratch.data();
      room = static_cast<size_t>(std::min<uint64_t>(scratch.size(), skip - produced));
    } else {
      const size_t have = out.size();
      const size_t grow = static_cast<size_t>(std::min<uint64_t>(want_out, uint64_t{1} << 24));
      out.resize(have + grow);
      dst = out.data() + have;
      room = grow;
    }
    zs.next_out = dst;
    zs.avail_out = static_cast<uInt>(room);
    const int rc = inflate(&zs, Z_NO_FLUSH);
    const size_t got = room - zs.avail_out;
    if (produced >= skip) out.resize(out.size() - room + got);
    produced += got;
    if (rc == Z_STREAM_END) {
      ended = true;
    } else if (rc != Z_OK && rc != Z_BUF_ERROR) {
      failure = zs.msg ? zs.msg : "corrupt data";
      break;
    }
  }
  inflateEnd(&zs);
  std::fclose(f);
  if (!failure.empty())
    throw Error(where + ": the zlib-compressed data is corrupt (" + failure + ")");
  if (produced < skip + count)
    throw Error(where + " is truncated: expected " + std::to_string(skip + count) +
                " bytes of voxel data after decompression, got " + std::to_string(produced));
  return out;
}

// What NDims, DimSize, ElementType and ElementNumberOfChannels say.
struct MetaLayout {
  SampleType sample = SampleType::kU8;
  long long ndims = 3;
  int64_t volumes = 1;  // the fourth DimSize
};

// Reads the grid into `v` (dims, channels) and returns the layout.
MetaLayout ReadMetaGrid(const Header& h, const std::string& where, Volume& v) {
  MetaLayout l;
  if (const std::string* ot = Find(h, "objecttype"); ot && ToLower(*ot) != "image")
    throw Error(where + ": ObjectType '" + *ot + "' is not an Image");
  const std::string* nd = Find(h, "ndims");
  if (!nd) throw Error(where + ": missing NDims");
  l.ndims = ParseInt(*nd, where + ": 'NDims'");
  if (l.ndims < 2 || l.ndims > 4)
    throw Error(where + ": NDims " + std::to_string(l.ndims) + " is not supported (2, 3 or 4)");
  const std::string* ds = Find(h, "dimsize");
  if (!ds) throw Error(where + ": missing DimSize");
  const std::vector<std::string> size_words = SplitWords(*ds);
  if (static_cast<long long>(size_words.size()) != l.ndims)
    throw Error(where + ": DimSize has " + std::to_string(size_words.size()) +
                " values for NDims " + std::to_string(l.ndims));
  std::array<int64_t, 4> sizes{1, 1, 1, 1};
  for (size_t a = 0; a < size_words.size(); ++a) {
    const long long n = ParseInt(size_words[a], where + ": 'DimSize'");
    if (n <= 0)
      throw Error(where + ": DimSize values must be positive, got '" + size_words[a] + "'");
    sizes[a] = n;
  }
  const std::string* et = Find(h, "elementtype");
  if (!et) throw Error(where + ": missing ElementType");
  const auto sample = ElementType(*et);
  if (!sample)
    throw Error(where + ": unsupported ElementType '" + *et +
                "' (MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_UINT, MET_INT, MET_FLOAT, "
                "MET_DOUBLE)");
  l.sample = *sample;
  if (const std::string* nc = Find(h, "elementnumberofchannels")) {
    const long long c = ParseInt(*nc, where + ": 'ElementNumberOfChannels'");
    if (c != 1 && !(c == 3 && l.sample == SampleType::kU8))
      throw Error(where + ": ElementNumberOfChannels " + *nc +
                  " is not supported (1, or 3 with MET_UCHAR for RGB)");
    v.channels = static_cast<int>(c);
  }
  v.dims = {sizes[0], sizes[1], sizes[2]};
  l.volumes = sizes[3];
  return l;
}

std::array<double, 3> ReadElementSpacing(const Header& h, long long ndims,
                                         const std::string& where) {
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  if (const std::string* es = Find(h, "elementspacing")) {
    const auto s =
        Numbers(*es, static_cast<size_t>(std::min<long long>(ndims, 3)), where, "ElementSpacing");
    for (size_t a = 0; a < s.size(); ++a) {
      if (!(s[a] != 0.0))
        throw Error(where + ": ElementSpacing value " + std::to_string(s[a]) + " must be non-zero");
      spacing[a] = std::fabs(s[a]);
    }
  }
  return spacing;
}

// The `bytes` of the volume that starts `skip_volumes` bytes into the data of ElementDataFile
// (LOCAL: after the header), raw or zlib (CompressedData), after HeaderSize (−1 for raw data:
// the data ends the file).
std::vector<uint8_t> ReadMetaVoxels(const Header& h, const MetaLayout& l, const std::string& path,
                                    const std::string& where, uint64_t bytes,
                                    uint64_t skip_volumes) {
  const bool compressed = Flag(h, {"compresseddata"}, where);
  if (const std::string* bd = Find(h, "binarydata"); bd && ToLower(*bd) == "false")
    throw Error(where + ": BinaryData = False (ASCII voxels) is not supported");
  uint64_t compressed_size = 0;
  if (const std::string* cs = Find(h, "compresseddatasize")) {
    const long long n = ParseInt(*cs, where + ": 'CompressedDataSize'");
    if (n < 0) throw Error(where + ": CompressedDataSize must be >= 0, got " + *cs);
    compressed_size = static_cast<uint64_t>(n);
  }
  long long header_size = 0;
  if (const std::string* hs = Find(h, "headersize")) {
    header_size = ParseInt(*hs, where + ": 'HeaderSize'");
    if (header_size < -1) throw Error(where + ": HeaderSize must be >= -1, got " + *hs);
  }
  const std::string& data_file = *Find(h, "elementdatafile");
  std::string data_path = path;
  uint64_t offset = h.data_offset;
  if (ToLower(data_file) != "local") {
    if (ToLower(data_file).rfind("list", 0) == 0 || data_file.find('%') != std::string::npos)
      throw Error(where + ": ElementDataFile '" + data_file +
                  "' names several files; only LOCAL or one data file is supported");
    fs::path p(data_file);
    if (p.is_relative()) p = fs::path(path).parent_path() / p;
    data_path = p.string();
    offset = 0;
    FileSize(data_path);
  }
  if (compressed) {
    if (header_size == -1)
      throw Error(where + ": HeaderSize = -1 is only valid for uncompressed data");
    return Inflate(data_path, offset + static_cast<uint64_t>(header_size), compressed_size,
                   skip_volumes, bytes, where);
  }
  if (header_size == -1) {
    const uint64_t size = FileSize(data_path);
    const uint64_t all = bytes * static_cast<uint64_t>(l.volumes);
    if (size < offset + all)
      throw Error("'" + data_path + "' is truncated: expected " + std::to_string(all) +
                  " bytes of voxel data, the file has " +
                  std::to_string(size > offset ? size - offset : 0));
    offset = size - all;
  } else {
    offset += static_cast<uint64_t>(header_size);
  }
  return ReadFileRange(data_path, offset + skip_volumes, bytes, "voxel data");
}

// ITK's AnatomicalOrientation letters name where each axis comes from: the opposite of where
// it points. Letters other than R, L, A, P, S, I become '?'.
std::string OppositeLetters(std::string letters) {
  static const std::map<char, char> kOpposite = {{'R', 'L'}, {'L', 'R'}, {'A', 'P'},
                                                 {'P', 'A'}, {'S', 'I'}, {'I', 'S'}};
  for (char& ch : letters) {
    const char up = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    const auto it = kOpposite.find(up);
    ch = it == kOpposite.end() ? '?' : it->second;
  }
  return letters;
}

// The index → LPS affine from TransformMatrix, else AnatomicalOrientation, else the spacing,
// with the origin from Offset.
Affine LpsAffine(const std::string* tm, const std::string* anatomical,
                 const std::string* origin_text, const std::array<double, 3>& spacing,
                 const std::string& where) {
  Affine lps{};
  lps[15] = 1.0;
  if (tm) {
    const auto m = Numbers(*tm, 9, where, "TransformMatrix");
    for (int col = 0; col < 3; ++col)
      for (int row = 0; row < 3; ++row)
        lps[static_cast<size_t>(row * 4 + col)] =
            m[static_cast<size_t>(3 * col + row)] * spacing[col];
  } else if (anatomical) {
    // AffineFromLetters gives RAS directions; express them in LPS like the matrix case.
    lps = LpsToRas(AffineFromLetters(OppositeLetters(*anatomical), spacing,
                                     where + ": AnatomicalOrientation '" + *anatomical + "'"));
    for (int row = 0; row < 3; ++row) lps[static_cast<size_t>(row * 4 + 3)] = 0.0;
  } else {
    for (int a = 0; a < 3; ++a) lps[static_cast<size_t>(a * 4 + a)] = spacing[a];
  }
  if (origin_text) {
    const auto o = Numbers(*origin_text, 3, where, "Offset");
    for (int row = 0; row < 3; ++row)
      lps[static_cast<size_t>(row * 4 + 3)] = o[static_cast<size_t>(row)];
  }
  return lps;
}

// Gives `v` the orientation the header claims, if it claims one (converted to RAS).
void ReadMetaOrientation(const Header& h, const std::array<double, 3>& spacing,
                         const std::string& where, Volume& v) {
  std::string which;
  const std::string* tm = FindAny(h, {"transformmatrix", "rotation", "orientation"}, &which);
  const std::string* origin_text = FindAny(h, {"offset", "origin", "position"}, &which);
  const std::string* anatomical = Find(h, "anatomicalorientation");
  if (!tm && !origin_text && !anatomical) return;
  const Affine lps = LpsAffine(tm, anatomical, origin_text, spacing, where);
  try {
    CheckAffine(lps, where);
  } catch (const Error& e) {
    throw Error(std::string(e.what()) + " (from TransformMatrix)");
  }
  const Affine ras = LpsToRas(lps);
  if (tm && anatomical) {
    const std::string from = OppositeLetters(OrientationLetters(ras));
    std::string given = *anatomical;
    for (char& ch : given) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    if (given != from)
      v.notices.push_back("'" + v.source + "': AnatomicalOrientation '" + *anatomical +
                          "' disagrees with the TransformMatrix (which says '" + from +
                          "'); the TransformMatrix is used");
  }
  SetOrientation(v, ras, OrientationSource::kMetaImage);
}

}  // namespace

Volume ReadMetaImage(const std::string& path, int64_t volume_index) {
  const std::string where = "MetaImage '" + path + "'";
  FileSize(path);
  const Header h = ReadHeader(path, where);
  Volume v;
  v.source = path;
  const MetaLayout l = ReadMetaGrid(h, where, v);
  const VolumeSlot slot =
      LocateVolume(v, SampleBytes(l.sample), volume_index, l.volumes, where, "its fourth DimSize");
  const std::array<double, 3> spacing = ReadElementSpacing(h, l.ndims, where);
  const bool big_endian = Flag(h, {"elementbyteordermsb", "binarydatabyteordermsb"}, where);
  std::vector<uint8_t> data = ReadMetaVoxels(h, l, path, where, slot.bytes, slot.offset);
  StoreSamples(std::move(data), l.sample, big_endian, v);
  v.spacing = spacing;
  ReadMetaOrientation(h, spacing, where, v);
  CheckFinite(v);
  return v;
}

}  // namespace zc::volume
