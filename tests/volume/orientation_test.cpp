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

}  // namespace
}  // namespace zc::volume
