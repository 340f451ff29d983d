#include "common/codec/zcv_file.h"

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstring>

#include "common/util/check.h"
#include "common/util/hash.h"

namespace zc::codec {
namespace {

constexpr char kMagic[8] = {'Z', 'C', 'V', 'O', 'L', '\r', '\n', '\x1a'};
constexpr char kTrailerMagic[8] = {'Z', 'C', 'V', 'E', 'N', 'D', '\0', '\0'};
constexpr const char* kSectionNames[3] = {"block table", "octree", "payload"};
constexpr size_t kDirectoryBytes = 3 * 16;

class ByteWriter {
 public:
  void U8(uint8_t v) { out_.push_back(v); }
  void U32(uint32_t v) { Raw(v, 4); }
  void I32(int32_t v) { Raw(static_cast<uint32_t>(v), 4); }
  void U64(uint64_t v) { Raw(v, 8); }
  void F64(double v) { Raw(std::bit_cast<uint64_t>(v), 8); }
  void Bytes(const void* p, size_t n) {
    const auto* b = static_cast<const uint8_t*>(p);
    out_.insert(out_.end(), b, b + n);
  }
  std::vector<uint8_t>& out() { return out_; }

 private:
  void Raw(uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(static_cast<uint8_t>(v >> (8 * i)));
  }
  std::vector<uint8_t> out_;
};

class ByteReader {
 public:
  ByteReader(std::span<const uint8_t> b, std::string what) : b_(b), what_(std::move(what)) {}
  uint8_t U8() { return static_cast<uint8_t>(Raw(1)); }
  uint32_t U32() { return static_cast<uint32_t>(Raw(4)); }
  int32_t I32() { return static_cast<int32_t>(static_cast<uint32_t>(Raw(4))); }
  uint64_t U64() { return Raw(8); }
  double F64() { return std::bit_cast<double>(Raw(8)); }
  void Skip(size_t n) {
    Need(n);
    pos_ += n;
  }
  size_t pos() const { return pos_; }

 private:
  void Need(size_t n) {
    if (pos_ + n > b_.size()) throw Error(what_ + ": header section truncated");
  }
  uint64_t Raw(int n) {
    Need(static_cast<size_t>(n));
    uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<uint64_t>(b_[pos_ + i]) << (8 * i);
    pos_ += static_cast<size_t>(n);
    return v;
  }
  std::span<const uint8_t> b_;
  std::string what_;
  size_t pos_ = 0;
};

void WriteHeaderFields(ByteWriter& w, const VolumeInfo& info) {
  for (auto d : info.dims) w.U64(static_cast<uint64_t>(d));
  for (auto s : info.spacing) w.F64(s);
  w.U8(static_cast<uint8_t>(info.voxel_type));
  w.U8(static_cast<uint8_t>(info.channels));
  w.U8(info.lossless ? 1 : 0);
  w.U8(static_cast<uint8_t>(info.average_shift));
  w.F64(info.rescale_slope);
  w.F64(info.rescale_intercept);
  w.F64(info.fixed_scale);
  w.F64(info.fixed_offset);
  for (auto v : info.sample_min) w.I32(v);
  for (auto v : info.sample_max) w.I32(v);
  w.F64(info.data_min);
  w.F64(info.data_max);
  w.U8(info.has_orientation ? static_cast<uint8_t>(info.orientation_source) : 0);
  for (auto v : info.orientation) w.F64(v);
  w.F64(info.target);
  w.F64(info.threshold);
  w.I32(info.step_level1);
  w.I32(info.step_level2);
  w.U64(info.details_total);
  w.U64(info.details_kept);
  w.F64(info.rmse);
  w.F64(info.psnr_db);
  w.F64(info.max_abs_error);
  for (auto h : info.histogram) w.U64(h);
  w.U8(static_cast<uint8_t>(info.predictor));
  w.F64(info.requested_psnr_db);
  w.F64(info.requested_max_error);
  for (float v : {info.deblock_alpha, info.deblock_beta, info.deblock_clip, info.deblock_weight})
    w.U32(std::bit_cast<uint32_t>(v));
}

VolumeInfo ReadHeaderFields(ByteReader& r, const std::string& name) {
  VolumeInfo info;
  auto bad = [&](const std::string& what) {
    throw Error(name + ": corrupt header section: " + what);
  };
  for (auto& d : info.dims) {
    const uint64_t v = r.U64();
    if (v == 0 || v > (uint64_t{1} << 40)) bad("dimension " + std::to_string(v) + " out of range");
    d = static_cast<int64_t>(v);
  }
  for (auto& s : info.spacing) {
    s = r.F64();
    if (!(std::isfinite(s) && s > 0)) bad("spacing must be finite and positive");
  }
  const uint8_t type = r.U8();
  if (type > 3) bad("unknown voxel type " + std::to_string(type));
  info.voxel_type = static_cast<volume::VoxelType>(type);
  info.channels = r.U8();
  if (!(info.channels == 1 || (info.channels == 3 && info.voxel_type == volume::VoxelType::kU8)))
    bad("unsupported channel count " + std::to_string(info.channels));
  info.lossless = r.U8() != 0;
  info.average_shift = r.U8();
  if (info.average_shift > 6) bad("average shift " + std::to_string(info.average_shift) + " > 6");
  info.rescale_slope = r.F64();
  info.rescale_intercept = r.F64();
  info.fixed_scale = r.F64();
  info.fixed_offset = r.F64();
  for (auto& v : info.sample_min) v = r.I32();
  for (auto& v : info.sample_max) v = r.I32();
  for (int c = 0; c < info.channels; ++c) {
    if (info.sample_min[c] > info.sample_max[c]) bad("sample range min > max");
    if (static_cast<int64_t>(info.sample_max[c]) - info.sample_min[c] > 65535)
      bad("sample range wider than 16 bits");
  }
  info.data_min = r.F64();
  info.data_max = r.F64();
  if (info.data_min > info.data_max) bad("value range min > max");
  if (!(std::fabs(info.data_min) <= FLT_MAX && std::fabs(info.data_max) <= FLT_MAX))
    bad("value range beyond float's");  // the renderer's tables take it in float
  const uint8_t orientation_source = r.U8();
  for (auto& v : info.orientation) v = r.F64();
  if (orientation_source != 0) {
    if (orientation_source > volume::kMaxOrientationSource)
      bad("unknown orientation source " + std::to_string(orientation_source));
    info.orientation_source = static_cast<volume::OrientationSource>(orientation_source);
    info.has_orientation = true;
    try {
      volume::CheckAffine(info.orientation, "orientation");
    } catch (const Error& e) {
      bad(e.what());
    }
    const auto s = volume::ColumnLengths(info.orientation);
    for (int a = 0; a < 3; ++a)
      if (std::fabs(s[a] - info.spacing[a]) > 1e-6 * s[a])
        bad("spacing disagrees with the orientation");
  } else {
    info.orientation = {};  // no claim: index × spacing
    try {
      volume::CheckAffine(volume::IndexAffine(info.spacing), "spacing");  // what a render uses
    } catch (const Error& e) {
      bad(e.what());
    }
  }
  info.target = r.F64();
  info.threshold = r.F64();
  info.step_level1 = r.I32();
  info.step_level2 = r.I32();
  if (info.step_level1 < 1 || info.step_level2 < 1) bad("quantization step < 1");
  info.details_total = r.U64();
  info.details_kept = r.U64();
  info.rmse = r.F64();
  info.psnr_db = r.F64();
  info.max_abs_error = r.F64();
  for (auto& h : info.histogram) h = r.U64();
  const uint8_t predictor = r.U8();
  if (predictor > 1) bad("unknown predictor " + std::to_string(predictor));
  info.predictor = static_cast<Predictor>(predictor);
  if (info.lossless && info.predictor != Predictor::kNone) bad("a lossless file with a predictor");
  info.requested_psnr_db = r.F64();
  info.requested_max_error = r.F64();
  for (float* v :
       {&info.deblock_alpha, &info.deblock_beta, &info.deblock_clip, &info.deblock_weight}) {
    *v = std::bit_cast<float>(r.U32());
    if (!(std::isfinite(*v) && *v >= 0)) bad("deblocking parameter not finite and >= 0");
  }
  if (info.deblock_weight > 1) bad("deblocking weight > 1");
  for (double v : {info.rescale_slope, info.rescale_intercept, info.fixed_scale, info.fixed_offset,
                   info.data_min, info.data_max, info.target, info.requested_psnr_db,
                   info.requested_max_error})
    if (!std::isfinite(v)) bad("non-finite value field");
  // Each dimension is ≤ 2^40, so the product is checked in double before any integer use.
  const double bytes = static_cast<double>(info.dims[0]) * static_cast<double>(info.dims[1]) *
                       static_cast<double>(info.dims[2]) * info.channels *
                       static_cast<double>(volume::VoxelTypeBytes(info.voxel_type));
  if (bytes > 0x1p62) bad("dimensions overflow");
  return info;
}

uint64_t Load64(std::span<const uint8_t> b, size_t at) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(b[at + i]) << (8 * i);
  return v;
}
uint32_t Load32(std::span<const uint8_t> b, size_t at) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<uint32_t>(b[at + i]) << (8 * i);
  return v;
}

void Store32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(v >> (8 * i));
}

// Where the section directory starts: right after the fixed-size header fields.
size_t DirectoryOffset() {
  ByteWriter w;
  WriteHeaderFields(w, VolumeInfo{});
  return 16 + w.out().size();
}

}  // namespace

std::vector<uint8_t> SerializeZcv(const EncodedVolume& e) {
  ByteWriter w;
  w.Bytes(kMagic, 8);
  w.U32(kZcvVersion);
  w.U32(0);  // header length, patched below
  WriteHeaderFields(w, e.info);
  const size_t dir_at = w.out().size();
  const size_t header_length = (dir_at + kDirectoryBytes + 7) & ~size_t{7};
  const uint64_t table_at = header_length;
  const uint64_t octree_at = table_at + e.block_table.size();
  const uint64_t payload_at = octree_at + e.octree.size();
  w.U64(table_at);
  w.U64(e.block_table.size());
  w.U64(octree_at);
  w.U64(e.octree.size());
  w.U64(payload_at);
  w.U64(e.payload.size());
  w.out().resize(header_length, 0);
  for (int i = 0; i < 4; ++i) w.out()[12 + i] = static_cast<uint8_t>(header_length >> (8 * i));
  const uint32_t crc_header = Crc32(w.out());
  auto& out = w.out();
  out.reserve(payload_at + e.payload.size() + kZcvTrailerBytes);
  out.insert(out.end(), e.block_table.begin(), e.block_table.end());
  out.insert(out.end(), e.octree.begin(), e.octree.end());
  out.insert(out.end(), e.payload.begin(), e.payload.end());
  w.Bytes(kTrailerMagic, 8);
  w.U32(crc_header);
  w.U32(Crc32(e.block_table));
  w.U32(Crc32(e.octree));
  w.U32(Crc32(e.payload));
  w.U64(out.size() + 12);
  const size_t trailer_at = out.size() - 32;
  w.U32(Crc32(std::span<const uint8_t>(out).subspan(trailer_at, 32)));
  return std::move(out);
}

void WriteZcv(const EncodedVolume& encoded, const std::string& path) {
  const auto bytes = SerializeZcv(encoded);
  WriteFileAtomic(path, bytes);
}

std::unique_ptr<ZcvFile> ZcvFile::Open(const std::string& path) {
  std::unique_ptr<ZcvFile> f(new ZcvFile());
  f->name_ = path;
  f->map_ = std::make_unique<MappedFile>(path);
  f->bytes_ = f->map_->bytes();
  f->Load();
  return f;
}

std::unique_ptr<ZcvFile> ZcvFile::FromBytes(std::vector<uint8_t> bytes, const std::string& name) {
  std::unique_ptr<ZcvFile> f(new ZcvFile());
  f->name_ = name;
  f->owned_ = std::move(bytes);
  f->bytes_ = f->owned_;
  f->Load();
  return f;
}

void ZcvFile::Load() {
  const auto b = bytes_;
  const std::string& n = name_;
  if (b.size() < 16)
    throw Error(n + ": header section truncated (file is " + std::to_string(b.size()) + " bytes)");
  if (std::memcmp(b.data(), kMagic, 8) != 0)
    throw Error(n + ": not a .zcv file (bad magic in header section)");
  const uint32_t version = Load32(b, 8);
  if (version < kZcvVersion)
    throw Error(n + ": .zcv format version " + std::to_string(version) +
                " was written by an older ZeroCast (this build reads version " +
                std::to_string(kZcvVersion) +
                "): compress the original again with `zerocast compress`");
  if (version != kZcvVersion)
    throw Error(n + ": unsupported .zcv version " + std::to_string(version) +
                " (this build reads version " + std::to_string(kZcvVersion) + ")");
  header_length_ = Load32(b, 12);
  if (header_length_ < 16 + kDirectoryBytes || header_length_ > b.size())
    throw Error(n + ": header section truncated or corrupt (header length " +
                std::to_string(header_length_) + ", file " + std::to_string(b.size()) + " bytes)");
  // The directory sits at the end of the header fields; find it by parsing the fields.
  ByteReader r(b.subspan(0, header_length_), n);
  r.Skip(16);
  // Locate the directory without trusting the fields: it follows a fixed-size field block.
  const size_t dir_at = DirectoryOffset();
  if (dir_at + kDirectoryBytes > header_length_) throw Error(n + ": header section truncated");
  for (int s = 0; s < 3; ++s) {
    offsets_[s] = Load64(b, dir_at + 16 * s);
    lengths_[s] = Load64(b, dir_at + 16 * s + 8);
  }
  uint64_t expect = header_length_;
  for (int s = 0; s < 3; ++s) {
    if (offsets_[s] != expect)
      throw Error(n + ": corrupt header section: " + kSectionNames[s] + " offset " +
                  std::to_string(offsets_[s]) + " does not follow the previous section");
    if (lengths_[s] > b.size() || offsets_[s] + lengths_[s] > b.size())
      throw Error(n + ": " + kSectionNames[s] + " section truncated (it needs bytes up to " +
                  std::to_string(offsets_[s] + lengths_[s]) + ", the file has " +
                  std::to_string(b.size()) + ")");
    expect = offsets_[s] + lengths_[s];
  }
  if (b.size() < expect + kZcvTrailerBytes)
    throw Error(n + ": trailer section truncated (file has " + std::to_string(b.size() - expect) +
                " of its " + std::to_string(kZcvTrailerBytes) + " bytes)");
  if (b.size() > expect + kZcvTrailerBytes)
    throw Error(n + ": " + std::to_string(b.size() - expect - kZcvTrailerBytes) +
                " unexpected bytes after the trailer section");
  const size_t t = expect;
  if (std::memcmp(b.data() + t, kTrailerMagic, 8) != 0)
    throw Error(n + ": corrupt trailer section (bad magic)");
  if (Crc32(b.subspan(t, 32)) != Load32(b, t + 32))
    throw Error(n + ": corrupt trailer section (checksum mismatch)");
  if (Load64(b, t + 24) != b.size())
    throw Error(n + ": corrupt trailer section (file length mismatch)");
  if (Crc32(b.subspan(0, header_length_)) != Load32(b, t + 8))
    throw Error(n + ": header section checksum mismatch (the file is corrupt)");
  for (int s = 0; s < 3; ++s)
    if (Crc32(b.subspan(offsets_[s], lengths_[s])) != Load32(b, t + 12 + 4 * s))
      throw Error(n + ": " + kSectionNames[s] + " section checksum mismatch (the file is corrupt)");
  VolumeInfo info = ReadHeaderFields(r, n);
  volume_ = std::make_unique<CompressedVolume>(info, b.subspan(offsets_[0], lengths_[0]),
                                               b.subspan(offsets_[1], lengths_[1]),
                                               b.subspan(offsets_[2], lengths_[2]), n);
}

void ResealZcv(std::vector<uint8_t>& bytes) {
  if (bytes.size() < 16 + kZcvTrailerBytes) return;
  const std::span<const uint8_t> b = bytes;
  const size_t t = bytes.size() - kZcvTrailerBytes;
  const uint64_t header_length = Load32(b, 12);
  if (header_length <= t) Store32(bytes, t + 8, Crc32(b.subspan(0, header_length)));
  const size_t dir_at = DirectoryOffset();
  if (dir_at + kDirectoryBytes <= std::min<uint64_t>(header_length, t)) {
    for (int s = 0; s < 3; ++s) {
      const uint64_t offset = Load64(b, dir_at + 16 * s), length = Load64(b, dir_at + 16 * s + 8);
      if (offset <= t && length <= t - offset)
        Store32(bytes, t + 12 + 4 * s, Crc32(b.subspan(offset, length)));
    }
  }
  Store32(bytes, t + 32, Crc32(b.subspan(t, 32)));
}

std::string ZcvFile::Sha256() const {
  if (sha256_.empty()) sha256_ = Sha256Hex(bytes_);
  return sha256_;
}

std::vector<ZcvFile::Section> ZcvFile::sections() const {
  std::vector<Section> out{{"header", 0, header_length_}};
  for (int s = 0; s < 3; ++s) out.push_back({kSectionNames[s], offsets_[s], lengths_[s]});
  out.push_back({"trailer", offsets_[2] + lengths_[2], kZcvTrailerBytes});
  return out;
}

VolumeInfo ReadZcvInfo(const std::string& path) {
  return ZcvFile::Open(path)->info();
}

}  // namespace zc::codec
