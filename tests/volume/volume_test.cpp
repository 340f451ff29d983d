#include "common/volume/volume.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/util/check.h"
#include "tests/support/test_volumes.h"

namespace zc::volume {
namespace {

using ::testing::HasSubstr;
using testing::MakeVolume;

TEST(VolumeModel, ParsesTypeNamesAndAliases) {
  EXPECT_EQ(ParseVoxelType("u8"), VoxelType::kU8);
  EXPECT_EQ(ParseVoxelType("uint16"), VoxelType::kU16);
  EXPECT_EQ(ParseVoxelType("int16"), VoxelType::kI16);
  EXPECT_EQ(ParseVoxelType("float"), VoxelType::kF32);
  EXPECT_EQ(ParseVoxelType("float32"), VoxelType::kF32);
  EXPECT_STREQ(VoxelTypeName(VoxelType::kI16), "i16");
  EXPECT_EQ(VoxelTypeBytes(VoxelType::kF32), 4u);
  try {
    ParseVoxelType("u12");
    FAIL() << "u12 accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("u12"));
  }
}

TEST(VolumeModel, CheckDimsRefusesNonPositiveAndOverflow) {
  EXPECT_NO_THROW(CheckDims({512, 512, 1440}, 2, "vm"));
  try {
    CheckDims({4, 0, 4}, 1, "zero.raw");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("zero.raw"));
    EXPECT_THAT(e.what(), HasSubstr("4x0x4"));
  }
  const int64_t big = int64_t{1} << 31;
  try {
    CheckDims({big, big, big}, 1, "huge.raw");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("huge.raw"));
    EXPECT_THAT(e.what(), HasSubstr("overflow"));
  }
  EXPECT_THROW(CheckDims({big, big, 1 << 20}, 4, "x"), Error);
  EXPECT_THROW(CheckDims({std::numeric_limits<int64_t>::max(), 2, 1}, 1, "x"), Error);
}

TEST(VolumeModel, StoredRangePerType) {
  Volume v = MakeVolume(VoxelType::kI16);
  ValueRange r = StoredRange(v);
  double lo = 1e9, hi = -1e9;
  for (int64_t i = 0; i < v.VoxelCount(); ++i) {
    lo = std::min(lo, v.StoredValue(i));
    hi = std::max(hi, v.StoredValue(i));
  }
  EXPECT_EQ(r.min, lo);
  EXPECT_EQ(r.max, hi);
  EXPECT_LT(r.min, 0.0);

  Volume rgb = MakeVolume(VoxelType::kU8, 3);
  r = StoredRange(rgb);
  EXPECT_GE(r.min, 0.0);
  EXPECT_LE(r.max, 255.0);

  Volume f = MakeVolume(VoxelType::kF32);
  r = StoredRange(f);
  EXPECT_FLOAT_EQ(static_cast<float>(r.min), -11.5f);
}

TEST(VolumeModel, CheckFiniteNamesSourceAndVoxel) {
  Volume v = MakeVolume(VoxelType::kF32, 1, {4, 3, 2});
  v.source = "scan.raw";
  EXPECT_NO_THROW(CheckFinite(v));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&v.data[4 * v.Index(1, 2, 1)], &nan, 4);
  try {
    CheckFinite(v);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("scan.raw"));
    EXPECT_THAT(e.what(), HasSubstr("(1,2,1)"));
    EXPECT_THAT(e.what(), HasSubstr("NaN"));
  }
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(&v.data[4 * v.Index(1, 2, 1)], &inf, 4);
  EXPECT_THROW(CheckFinite(v), Error);
}

TEST(VolumeModel, CheckConsistentCatchesBadFields) {
  Volume v = MakeVolume(VoxelType::kU16);
  EXPECT_NO_THROW(CheckConsistent(v));
  Volume bad = v;
  bad.data.pop_back();
  EXPECT_THROW(CheckConsistent(bad), Error);
  bad = v;
  bad.spacing[1] = 0.0;
  EXPECT_THROW(CheckConsistent(bad), Error);
  bad = v;
  bad.channels = 3;
  EXPECT_THROW(CheckConsistent(bad), Error);  // RGB must be u8
  bad = v;
  bad.rescale_slope = 0.0;
  EXPECT_THROW(CheckConsistent(bad), Error);
}

TEST(VolumeModel, DataValueAppliesRescale) {
  Volume v = MakeVolume(VoxelType::kI16);
  v.rescale_slope = 2.0;
  v.rescale_intercept = -1024.0;
  EXPECT_EQ(v.DataValue(3), v.StoredValue(3) * 2.0 - 1024.0);
}

}  // namespace
}  // namespace zc::volume
