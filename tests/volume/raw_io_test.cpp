#include "common/volume/raw_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "common/util/check.h"
#include "common/volume/io.h"
#include "tests/support/test_volumes.h"

namespace zc::volume {
namespace {

using ::testing::HasSubstr;
using namespace zc::volume::testing;

TEST(RawIo, RoundTripEveryTypeThroughSidecar) {
  ScratchDir dir;
  for (const Layout& l : AllLayouts()) {
    SCOPED_TRACE(l.name);
    Volume v = MakeVolume(l.type, l.channels);
    const std::string path = dir.File(std::string("vol_") + l.name + ".raw");
    WriteVolume(v, path);
    EXPECT_EQ(fs::file_size(path), v.ByteSize());  // headerless
    EXPECT_TRUE(fs::exists(path + ".json"));
    const Volume back = ReadVolume(path);
    ExpectSameVoxels(v, back);
    ExpectSameGeometry(v, back);
    EXPECT_EQ(back.source, path);
  }
}

TEST(RawIo, ExplicitOptionsBothEndians) {
  ScratchDir dir;
  for (const Layout& l : AllLayouts()) {
    SCOPED_TRACE(l.name);
    const Volume v = MakeVolume(l.type, l.channels);
    for (bool big : {false, true}) {
      const std::string path = dir.File(std::string(l.name) + (big ? "_be.raw" : "_le.raw"));
      const size_t width = VoxelTypeBytes(l.type);
      WriteBytes(path, big ? BigEndian(v.data, width) : v.data);
      RawOptions opt;
      opt.dims = v.dims;
      opt.type = l.type;
      opt.spacing = std::array<double, 3>{0.5, 1.25, 2.0};
      opt.big_endian = big;
      opt.channels = l.channels;
      const Volume back = ReadVolume(path, opt);
      ExpectSameVoxels(v, back);
      ExpectSameGeometry(v, back);
    }
  }
}

TEST(RawIo, SidecarWithReplacedExtensionAndBigEndian) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kI16);
  WriteBytes(dir.File("ct.img"), BigEndian(v.data, 2));
  WriteText(dir.File("ct.json"),
            R"({"dims": [5, 4, 3], "type": "int16", "spacing": [0.5, 1.25, 2.0],
                "endian": "big", "rescale_slope": 1, "rescale_intercept": -1024})");
  ASSERT_EQ(FindRawSidecar(dir.File("ct.img")), dir.File("ct.json"));
  const Volume back = ReadVolume(dir.File("ct.img"));
  ExpectSameVoxels(v, back);
  ExpectSameGeometry(v, back);
  EXPECT_EQ(back.rescale_intercept, -1024.0);
}

TEST(RawIo, SidecarCarriesRescaleAndOrientation) {
  ScratchDir dir;
  Volume v = MakeVolume(VoxelType::kU16);
  v.rescale_slope = 0.25;
  v.rescale_intercept = -3.5;
  v.has_orientation = true;
  v.orientation = {-0.5, 0, 0, 10, 0, 1.25, 0, -20, 0, 0, 2, 30, 0, 0, 0, 1};
  WriteVolume(v, dir.File("a.raw"));
  const Volume back = ReadVolume(dir.File("a.raw"));
  EXPECT_EQ(back.rescale_slope, 0.25);
  EXPECT_EQ(back.rescale_intercept, -3.5);
  EXPECT_TRUE(back.has_orientation);
  EXPECT_EQ(back.orientation, v.orientation);
}

TEST(RawIo, FlagsOverrideSidecarSpacing) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU8);
  WriteVolume(v, dir.File("a.raw"));
  RawOptions opt;
  opt.spacing = std::array<double, 3>{3.0, 3.0, 3.0};
  EXPECT_EQ(ReadVolume(dir.File("a.raw"), opt).spacing[0], 3.0);
}

TEST(RawIo, MissingDimsOrTypeNamesTheFlag) {
  ScratchDir dir;
  const std::string path = dir.File("bare.raw");
  WriteBytes(path, std::vector<uint8_t>(64, 1));
  std::string msg = ErrorOf([&] { ReadVolume(path); });
  EXPECT_THAT(msg, HasSubstr(path));
  EXPECT_THAT(msg, HasSubstr("--dims"));
  EXPECT_THAT(msg, HasSubstr("--type"));
  EXPECT_THAT(msg, HasSubstr(".json"));

  RawOptions only_type;
  only_type.type = VoxelType::kU8;
  msg = ErrorOf([&] { ReadVolume(path, only_type); });
  EXPECT_THAT(msg, HasSubstr("--dims"));

  RawOptions only_dims;
  only_dims.dims = std::array<int64_t, 3>{4, 4, 4};
  msg = ErrorOf([&] { ReadVolume(path, only_dims); });
  EXPECT_THAT(msg, HasSubstr("--type"));
}

TEST(RawIo, TruncatedAndOversizedFilesSayExpectedAndActualBytes) {
  ScratchDir dir;
  const std::string path = dir.File("short.raw");
  WriteBytes(path, std::vector<uint8_t>(100, 0));
  RawOptions opt;
  opt.dims = std::array<int64_t, 3>{4, 4, 4};
  opt.type = VoxelType::kU16;
  std::string msg = ErrorOf([&] { ReadVolume(path, opt); });
  EXPECT_THAT(msg, HasSubstr(path));
  EXPECT_THAT(msg, HasSubstr("truncated"));
  EXPECT_THAT(msg, HasSubstr("128"));
  EXPECT_THAT(msg, HasSubstr("100"));

  opt.type = VoxelType::kU8;  // 64 bytes expected, 100 present
  msg = ErrorOf([&] { ReadVolume(path, opt); });
  EXPECT_THAT(msg, HasSubstr("64"));
  EXPECT_THAT(msg, HasSubstr("100"));
}

TEST(RawIo, RefusesNaNInFloatData) {
  ScratchDir dir;
  Volume v = MakeVolume(VoxelType::kF32, 1, {3, 3, 3});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&v.data[4 * 13], &nan, 4);
  const std::string path = dir.File("nan.raw");
  WriteBytes(path, v.data);
  RawOptions opt;
  opt.dims = v.dims;
  opt.type = VoxelType::kF32;
  const std::string msg = ErrorOf([&] { ReadVolume(path, opt); });
  EXPECT_THAT(msg, HasSubstr(path));
  EXPECT_THAT(msg, HasSubstr("NaN"));
  EXPECT_THAT(msg, HasSubstr("(1,1,1)"));
}

TEST(RawIo, RefusesOverflowingDims) {
  ScratchDir dir;
  const std::string path = dir.File("tiny.raw");
  WriteBytes(path, std::vector<uint8_t>(8, 0));
  RawOptions opt;
  const int64_t big = int64_t{1} << 31;
  opt.dims = std::array<int64_t, 3>{big, big, big};
  opt.type = VoxelType::kU8;
  const std::string msg = ErrorOf([&] { ReadVolume(path, opt); });
  EXPECT_THAT(msg, HasSubstr(path));
  EXPECT_THAT(msg, HasSubstr("overflow"));
}

TEST(RawIo, BadSidecarFieldsAreNamed) {
  ScratchDir dir;
  const std::string path = dir.File("v.raw");
  WriteBytes(path, std::vector<uint8_t>(8, 0));
  struct Case {
    const char* json;
    const char* expect;
  };
  const Case cases[] = {
      {R"({"dims": [2, 2, 2], "type": "u12"})", "type"},
      {R"({"dims": [2, 2], "type": "u8"})", "dims"},
      {R"({"dims": [2, -2, 2], "type": "u8"})", "dims"},
      {R"({"type": "u8"})", "dims"},
      {R"({"dims": [2, 2, 2]})", "type"},
      {R"({"dims": [2, 2, 2], "type": "u8", "spacing": [1, 0, 1]})", "spacing"},
      {R"({"dims": [2, 2, 2], "type": "u8", "endian": "middle"})", "endian"},
      {R"({"dims": [2, 2, 2], "type": "u16", "channels": 3})", "RGB"},
      {R"({"dims": [2, 2, 2], "type": )", "JSON"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.json);
    WriteText(path + ".json", c.json);
    const std::string msg = ErrorOf([&] { ReadVolume(path); });
    EXPECT_THAT(msg, HasSubstr("v.raw"));
    EXPECT_THAT(msg, HasSubstr(c.expect));
  }
}

TEST(RawIo, NonexistentFileIsNamed) {
  const std::string path = "/nonexistent/zc/volume.raw";
  RawOptions opt;
  opt.dims = std::array<int64_t, 3>{2, 2, 2};
  opt.type = VoxelType::kU8;
  const std::string msg = ErrorOf([&] { ReadVolume(path, opt); });
  EXPECT_THAT(msg, HasSubstr(path));
}

}  // namespace
}  // namespace zc::volume
