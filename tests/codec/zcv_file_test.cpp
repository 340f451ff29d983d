#include <gtest/gtest.h>

#include <filesystem>

#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/util/check.h"
#include "common/util/file.h"
#include "common/util/hash.h"
#include "tests/support/test_volumes.h"

namespace zc::codec {
namespace {

std::vector<uint8_t> SampleFile() {
  EncodeOptions o;
  o.target = 0.1;
  return SerializeZcv(Encode(test::Phantom({40, 35, 30}, volume::VoxelType::kU16, 4095), o));
}

std::string ErrorOf(std::vector<uint8_t> bytes) {
  try {
    ZcvFile::FromBytes(std::move(bytes), "bad.zcv");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ZcvFile, OpensWhatWasWritten) {
  const auto bytes = SampleFile();
  const auto f = ZcvFile::FromBytes(bytes, "ok.zcv");
  EXPECT_EQ(f->info().dims, (std::array<int64_t, 3>{40, 35, 30}));
  EXPECT_EQ(f->file_size(), bytes.size());
  EXPECT_EQ(f->Sha256().size(), 64u);
}

TEST(ZcvFile, MemoryMappedOpenMatchesBytes) {
  const auto bytes = SampleFile();
  const auto path = (std::filesystem::temp_directory_path() / "zc_mapped_test.zcv").string();
  WriteFileAtomic(path, bytes);
  const auto f = ZcvFile::Open(path);
  EXPECT_EQ(f->Sha256(), ZcvFile::FromBytes(bytes, "x")->Sha256());
  std::filesystem::remove(path);
}

TEST(ZcvFile, CorruptionInEverySectionIsNamed) {
  const auto bytes = SampleFile();
  const auto f = ZcvFile::FromBytes(bytes, "ok.zcv");
  for (const auto& s : f->sections()) {
    SCOPED_TRACE(s.name);
    for (uint64_t at : {s.offset + 12 + (s.length > 40 ? 8 : 0), s.offset + s.length / 2,
                        s.offset + s.length - 1}) {
      if (at < s.offset || at >= s.offset + s.length) continue;
      auto bad = bytes;
      bad[at] ^= 0x5a;
      const std::string msg = ErrorOf(bad);
      ASSERT_FALSE(msg.empty()) << "corruption at byte " << at << " not detected";
      EXPECT_NE(msg.find(s.name), std::string::npos) << msg;
      EXPECT_NE(msg.find("bad.zcv"), std::string::npos) << msg;
    }
  }
}

TEST(ZcvFile, TruncationAnywhereIsNamed) {
  const auto bytes = SampleFile();
  const auto f = ZcvFile::FromBytes(bytes, "ok.zcv");
  for (const auto& s : f->sections()) {
    SCOPED_TRACE(s.name);
    const uint64_t cut = s.offset + s.length / 2;
    std::vector<uint8_t> shorter(bytes.begin(), bytes.begin() + static_cast<long>(cut));
    const std::string msg = ErrorOf(shorter);
    ASSERT_FALSE(msg.empty());
    EXPECT_NE(msg.find(s.name), std::string::npos) << msg;
    EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  }
  for (size_t n : {size_t{0}, size_t{5}, size_t{15}}) {
    std::vector<uint8_t> tiny(bytes.begin(), bytes.begin() + static_cast<long>(n));
    EXPECT_NE(ErrorOf(tiny).find("header"), std::string::npos);
  }
}

TEST(ZcvFile, RejectsForeignFilesAndVersions) {
  auto bytes = SampleFile();
  auto other = bytes;
  other[0] = 'X';
  EXPECT_NE(ErrorOf(other).find("not a .zcv file"), std::string::npos);
  auto version = bytes;
  version[8] = 99;
  EXPECT_NE(ErrorOf(version).find("unsupported .zcv version 99"), std::string::npos);
  auto longer = bytes;
  longer.push_back(0);
  EXPECT_NE(ErrorOf(longer).find("after the trailer"), std::string::npos);
}

TEST(ZcvFile, MissingFileIsAnError) {
  EXPECT_THROW(ZcvFile::Open("/nonexistent/volume.zcv"), Error);
}

// The file keeps the orientation and its source. A file of an older version (whose cells decode
// differently) is refused with a message saying how to get a readable one; a newer one is
// refused as unsupported.
TEST(ZcvFile, OrientationAndOlderVersions) {
  auto v = test::Phantom({20, 18, 16}, volume::VoxelType::kU8, 200);
  volume::SetOrientation(v, volume::AffineFromLetters("PIL", {0.5, 1, 2}, "test"),
                         volume::OrientationSource::kNrrdSpace);
  EncodeOptions o;
  o.target = 0.1;
  auto bytes = SerializeZcv(Encode(v, o));
  const auto f = ZcvFile::FromBytes(bytes, "v5.zcv");
  EXPECT_TRUE(f->info().has_orientation);
  EXPECT_EQ(f->info().orientation_source, volume::OrientationSource::kNrrdSpace);
  EXPECT_EQ(f->info().orientation, v.orientation);
  // The same bytes under other versions, checksums redone.
  const size_t header_length = bytes[12] | bytes[13] << 8 | bytes[14] << 16;
  const size_t t = bytes.size() - kZcvTrailerBytes;
  auto with_version = [&](uint8_t version) {
    auto b = bytes;
    b[8] = version;
    auto put32 = [&](size_t at, uint32_t x) {
      for (int i = 0; i < 4; ++i) b[at + i] = static_cast<uint8_t>(x >> (8 * i));
    };
    put32(t + 8, Crc32(std::span<const uint8_t>(b).subspan(0, header_length)));
    put32(t + 32, Crc32(std::span<const uint8_t>(b).subspan(t, 32)));
    return b;
  };
  for (const int old : {3, 4, 5})
    EXPECT_NE(ErrorOf(with_version(static_cast<uint8_t>(old))).find("compress the original again"),
              std::string::npos)
        << int(old);
  EXPECT_NE(ErrorOf(with_version(7)).find("unsupported .zcv version 7"), std::string::npos);
}

}  // namespace
}  // namespace zc::codec
