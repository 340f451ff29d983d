#include "common/volume/orientation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/util/check.h"

namespace zc::volume {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const Affine& m) {
  try {
    CheckAffine(m, "'x.nii'");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Orientation, LettersRoundTripEveryAxisCode) {
  for (const char* code : {"RAS", "LAS", "LPS", "RPI", "ASR", "SLP", "IPR", "PIL"}) {
    SCOPED_TRACE(code);
    const Affine m = AffineFromLetters(code, {0.5, 1, 2}, "--orientation");
    EXPECT_EQ(OrientationLetters(m), code);
    EXPECT_EQ(ColumnLengths(m), (std::array<double, 3>{0.5, 1, 2}));
    EXPECT_EQ(ErrorOf(m), "");
  }
  EXPECT_EQ(AffineFromLetters("ras", {1, 1, 1}, "f"), IndexAffine({1, 1, 1}));
  for (const char* bad : {"RAR", "RA", "RASS", "XYZ", "LRS"})
    EXPECT_THROW(AffineFromLetters(bad, {1, 1, 1}, "--orientation"), Error) << bad;
}

TEST(Orientation, ObliqueAffinesTakeTheNearestAxes) {
  const double t = 20 * std::numbers::pi / 180;
  Affine m = IndexAffine({1, 1, 1});
  m[0] = std::cos(t);
  m[4] = std::sin(t);
  m[1] = -std::sin(t);
  m[5] = std::cos(t);
  EXPECT_EQ(OrientationLetters(m), "RAS");
  EXPECT_EQ(ErrorOf(m), "");
  EXPECT_EQ(OrientationLetters(LpsToRas(m)), "LPS");
}

TEST(Orientation, BadAffinesAreRefusedWithTheReason) {
  Affine m = IndexAffine({1, 1, 1});
  m[2] = 0.2;  // column 2 leans toward x: sheared
  EXPECT_THAT(ErrorOf(m), HasSubstr("sheared"));
  EXPECT_THAT(ErrorOf(m), HasSubstr("x.nii"));
  m = IndexAffine({1, 1, 1});
  m[5] = 0;
  EXPECT_THAT(ErrorOf(m), HasSubstr("column 1 is zero"));
  m = IndexAffine({1, 1, 1});
  m[3] = NAN;
  EXPECT_THAT(ErrorOf(m), HasSubstr("non-finite"));
  m = IndexAffine({1, 1, 1});
  m[14] = 1;
  EXPECT_THAT(ErrorOf(m), HasSubstr("last row"));
}

// Numbers a header can hold but no grid has (a spacing of 1e300 once aborted the master and
// the renderer): refused at reading, naming the spacing or the origin.
TEST(Orientation, SpacingsAndOriginsBeyondAnyGridAreRefused) {
  EXPECT_THAT(ErrorOf(IndexAffine({1e300, 1, 1})),
              HasSubstr("spacing 1e+300 or more along index axis 0"));
  EXPECT_THAT(ErrorOf(IndexAffine({1, 1e308, 1e308})), HasSubstr("along index axis 1"));
  EXPECT_THAT(ErrorOf(IndexAffine({1, 1, 1e-300})),
              HasSubstr("spacing along index axis 2 is below 1e-06 mm"));
  EXPECT_THAT(ErrorOf(IndexAffine({1, 1, 1e-8})), HasSubstr("along index axis 2 is outside"));
  EXPECT_THAT(ErrorOf(IndexAffine({1e-5, 1, 100})), HasSubstr("differ by more than a factor"));
  Affine m = IndexAffine({1, 1, 1});
  m[7] = -2e9;
  EXPECT_THAT(ErrorOf(m), HasSubstr("the origin -2e+09 mm along world axis 1"));
  EXPECT_NO_THROW(CheckAffine(IndexAffine({1e-3, 0.5, 900}), "fine"));  // electron to coarse CT
  EXPECT_NO_THROW(CheckAffine(IndexAffine({1e5, 1e5, 2e5}), "fine"));   // a planet's grid, in mm
}

}  // namespace
}  // namespace zc::volume
