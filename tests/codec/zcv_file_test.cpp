#include <gtest/gtest.h>

#include <filesystem>

#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/util/check.h"
#include "common/util/file.h"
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

}  // namespace
}  // namespace zc::codec
