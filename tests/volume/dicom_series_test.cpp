#include "common/volume/dicom_series.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "common/volume/io.h"
#include "tests/support/run_command.h"
#include "tests/support/test_volumes.h"

namespace zc::volume {
namespace {

using ::testing::HasSubstr;
using namespace zc::volume::testing;

const std::string kSeriesDir = std::string(ZC_SHARED_DATA_DIR) + "/dicom-mr-brain-pd";
const std::string kPydicomDir = "/usr/lib/python3/dist-packages/pydicom/data/test_files";

std::string SeriesFile(int n) {
  char name[32];
  std::snprintf(name, sizeof name, "/brain_%03d.dcm", n);
  return kSeriesDir + name;
}

#define REQUIRE_SERIES()                                            \
  if (!fs::exists(SeriesFile(2)))                                   \
  GTEST_SKIP() << "shared DICOM series not present (" << kSeriesDir \
               << " missing; it ships with development checkouts only)"

#define REQUIRE_PYDICOM(file)                                                               \
  if (!fs::exists(kPydicomDir + "/" + file))                                                \
  GTEST_SKIP() << "python3-pydicom test data not installed (" << kPydicomDir << "/" << file \
               << " missing)"

// A generated CT series (tests/support/make_dicom_series.py, from pydicom's real CT slice) in
// `dir`; false (after a skip message) without python3-pydicom.
#define MAKE_SERIES(dir, flags)                                                               \
  REQUIRE_PYDICOM("CT_small.dcm");                                                            \
  {                                                                                           \
    const auto made =                                                                         \
        zc::test::RunCommand(std::string("/usr/bin/python3 ") + ZC_SOURCE_DIR +               \
                             "/tests/support/make_dicom_series.py " + (dir) + " " + (flags)); \
    ASSERT_EQ(made.status, 0) << made.out;                                                    \
  }

// The generated series' stored value at (i, j, k): see make_dicom_series.py.
int StoredValueAt(int64_t i, int64_t j, int64_t k) {
  return static_cast<int>((7 * i + 13 * j + 29 * k) % 500) - 200;
}

double Sum(const Volume& v) {
  double s = 0.0;
  for (int64_t i = 0; i < v.VoxelCount(); ++i)
    for (int c = 0; c < v.channels; ++c) s += v.StoredValue(i, c);
  return s;
}

TEST(DicomSeries, RealMrSeries) {
  REQUIRE_SERIES();
  ASSERT_TRUE(IsDicomDirectory(kSeriesDir));
  const Volume v = ReadVolume(kSeriesDir);
  EXPECT_EQ(v.dims, (std::array<int64_t, 3>{256, 256, 20}));
  EXPECT_EQ(v.type, VoxelType::kI16);
  EXPECT_EQ(v.channels, 1);
  EXPECT_NEAR(v.spacing[0], 0.859375, 1e-6);
  EXPECT_NEAR(v.spacing[1], 0.859375, 1e-6);
  EXPECT_NEAR(v.spacing[2], 6.9, 0.2);  // from positions; SliceThickness says 2
  const ValueRange r = StoredRange(v);
  EXPECT_EQ(r.min, 0.0);
  EXPECT_EQ(r.max, 1059.0);
  EXPECT_EQ(v.rescale_slope, 1.0);
  EXPECT_EQ(v.rescale_intercept, 0.0);
  ASSERT_TRUE(v.has_orientation);
  // First slice (lowest position) sits at IPP (-110.5, -78.3063, -72.7575) LPS → RAS.
  EXPECT_NEAR(v.orientation[3], 110.5, 1e-3);
  EXPECT_NEAR(v.orientation[7], 78.3063, 1e-3);
  EXPECT_NEAR(v.orientation[11], -72.7575, 1e-3);
}

// Pixels, geometry and rescale of a CT series whose files are named against the order of their
// positions, with a SliceThickness that is not the spacing.
TEST(DicomSeries, GeneratedCtSeriesReadsPixelsGeometryAndRescale) {
  ScratchDir dir;
  MAKE_SERIES(dir.path().string(), "");
  ASSERT_TRUE(IsDicomDirectory(dir.path().string()));
  const Volume v = ReadVolume(dir.path().string());
  ASSERT_EQ(v.dims, (std::array<int64_t, 3>{40, 32, 12}));
  EXPECT_EQ(v.type, VoxelType::kI16);
  EXPECT_NEAR(v.spacing[0], 0.9, 1e-9);  // column spacing: along a row
  EXPECT_NEAR(v.spacing[1], 0.7, 1e-9);
  EXPECT_NEAR(v.spacing[2], 2.5, 1e-6);  // from positions, not SliceThickness (1)
  EXPECT_EQ(v.rescale_slope, 1.0);
  EXPECT_EQ(v.rescale_intercept, -1024.0);
  int wrong = 0;
  for (int64_t k = 0; k < 12; ++k)
    for (int64_t j = 0; j < 32; ++j)
      for (int64_t i = 0; i < 40; ++i)
        wrong += v.StoredValue(v.Index(i, j, k)) != StoredValueAt(i, j, k);
  EXPECT_EQ(wrong, 0);
  ASSERT_TRUE(v.has_orientation);
  EXPECT_EQ(v.orientation_source, OrientationSource::kDicom);
  // LPS (row +x, column +y, normal +z) → RAS: x and y flip; the first slice at (-20, -30, -40).
  const double expected[12] = {-0.9, 0, 0, 20, 0, -0.7, 0, 30, 0, 0, 2.5, -40};
  for (int e = 0; e < 12; ++e) EXPECT_NEAR(v.orientation[e], expected[e], 1e-6) << e;
}

// An oblique acquisition (rows turned 30° about the superior axis) keeps its rotation.
TEST(DicomSeries, ObliqueSeriesKeepsItsRotation) {
  ScratchDir dir;
  MAKE_SERIES(dir.path().string(), "--oblique");
  const Volume v = ReadVolume(dir.path().string());
  ASSERT_TRUE(v.has_orientation);
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  // Column a of the affine: spacing × the LPS direction with x and y negated.
  const double expected[12] = {-0.9 * c, 0.7 * s, 0, 20, -0.9 * s, -0.7 * c, 0, 30, 0, 0, 2.5, -40};
  for (int e = 0; e < 12; ++e) EXPECT_NEAR(v.orientation[e], expected[e], 1e-6) << e;
  EXPECT_EQ(v.StoredValue(v.Index(39, 31, 11)), StoredValueAt(39, 31, 11));
}

TEST(DicomSeries, GeneratedSeriesWithAGapOrTwoSlicesAtOnePositionIsRefused) {
  {
    ScratchDir dir;
    MAKE_SERIES(dir.path().string(), "--skip 5");
    const std::string msg = ErrorOf([&] { ReadVolume(dir.path().string()); });
    EXPECT_THAT(msg, HasSubstr("evenly spaced"));
  }
  ScratchDir dir;
  MAKE_SERIES(dir.path().string(), "--duplicate 3");
  const std::string msg = ErrorOf([&] { ReadVolume(dir.path().string()); });
  EXPECT_THAT(msg, HasSubstr("same slice position"));
  EXPECT_THAT(msg, HasSubstr("IM0009"));
}

TEST(DicomSeries, SortsByPositionNotFileName) {
  REQUIRE_SERIES();
  const Volume original = ReadVolume(kSeriesDir);
  ScratchDir dir;
  // Reverse the naming (and drop .dcm on some: the DICM preamble is enough).
  for (int n = 2; n <= 20; ++n) {
    const std::string name =
        n % 2 ? Cat("IM", std::to_string(100 - n)) : Cat("slice", std::to_string(100 - n), ".dcm");
    fs::copy_file(SeriesFile(n), dir.File(name));
  }
  ASSERT_TRUE(IsDicomDirectory(dir.path().string()));
  const Volume v = ReadVolume(dir.path().string());
  ASSERT_EQ(v.dims[2], 19);
  const size_t slice = 256 * 256 * 2;
  EXPECT_TRUE(std::equal(v.data.begin(), v.data.end(),
                         original.data.begin() + static_cast<std::ptrdiff_t>(slice)));
}

TEST(DicomSeries, DuplicatePositionIsRefused) {
  REQUIRE_SERIES();
  ScratchDir dir;
  fs::copy_file(SeriesFile(2), dir.File("a.dcm"));
  fs::copy_file(SeriesFile(3), dir.File("b.dcm"));
  fs::copy_file(SeriesFile(3), dir.File("c.dcm"));
  const std::string msg = ErrorOf([&] { ReadVolume(dir.path().string()); });
  EXPECT_THAT(msg, HasSubstr("same slice position"));
  EXPECT_THAT(msg, HasSubstr("b.dcm"));
  EXPECT_THAT(msg, HasSubstr("c.dcm"));
}

TEST(DicomSeries, MissingSliceIsRefused) {
  REQUIRE_SERIES();
  ScratchDir dir;
  for (int n : {2, 3, 4, 6, 7})
    fs::copy_file(SeriesFile(n), dir.File(fs::path(SeriesFile(n)).filename().string()));
  const std::string msg = ErrorOf([&] { ReadVolume(dir.path().string()); });
  EXPECT_THAT(msg, HasSubstr("evenly spaced"));
  EXPECT_THAT(msg, HasSubstr("brain_006.dcm"));
}

TEST(DicomSeries, CorruptFileIsNamed) {
  REQUIRE_SERIES();
  ScratchDir dir;
  fs::copy_file(SeriesFile(2), dir.File("a.dcm"));
  WriteText(dir.File("b.dcm"), "definitely not DICOM");
  const std::string msg = ErrorOf([&] { ReadVolume(dir.path().string()); });
  EXPECT_THAT(msg, HasSubstr("b.dcm"));
}

TEST(DicomSeries, NotADicomFileAlone) {
  ScratchDir dir;
  WriteText(dir.File("x.dcm"), "garbage");
  EXPECT_TRUE(IsDicomDirectory(dir.path().string()));
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.path().string()); }), HasSubstr("x.dcm"));
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("x.dcm")); }), HasSubstr("x.dcm"));
}

TEST(DicomSeries, DetectionNeedsExtensionOrPreamble) {
  ScratchDir dir;
  WriteText(dir.File("IM0001"), std::string(200, 'x'));
  EXPECT_FALSE(IsDicomDirectory(dir.path().string()));
  std::string preamble(128, '\0');
  preamble += "DICM";
  preamble += std::string(16, '\0');
  WriteText(dir.File("IM0002"), preamble);
  EXPECT_TRUE(IsDicomFile(dir.File("IM0002")));
  EXPECT_TRUE(IsDicomDirectory(dir.path().string()));
}

TEST(DicomSeries, CtSliceKeepsSignedPixelsAndRescale) {
  REQUIRE_PYDICOM("CT_small.dcm");
  const Volume v = ReadVolume(kPydicomDir + "/CT_small.dcm");
  EXPECT_EQ(v.dims, (std::array<int64_t, 3>{128, 128, 1}));
  EXPECT_EQ(v.type, VoxelType::kI16);
  EXPECT_EQ(v.rescale_slope, 1.0);
  EXPECT_EQ(v.rescale_intercept, -1024.0);
  EXPECT_NEAR(v.spacing[0], 0.661468, 1e-5);
  const ValueRange r = StoredRange(v);
  EXPECT_EQ(r.min, 128.0);
  EXPECT_EQ(r.max, 2191.0);
  EXPECT_EQ(Sum(v), 14826310.0);
}

TEST(DicomSeries, BigEndianTransferSyntaxMatchesLittleEndian) {
  REQUIRE_PYDICOM("MR_small_bigendian.dcm");
  const Volume be = ReadVolume(kPydicomDir + "/MR_small_bigendian.dcm");
  const Volume le = ReadVolume(kPydicomDir + "/MR_small.dcm");
  ExpectSameVoxels(le, be);
  EXPECT_EQ(Sum(le), 2125338.0);
}

TEST(DicomSeries, RgbMultiFrameFile) {
  REQUIRE_PYDICOM("SC_rgb_rle_2frame.dcm");
  const Volume v = ReadVolume(kPydicomDir + "/SC_rgb_rle_2frame.dcm");
  EXPECT_EQ(v.dims, (std::array<int64_t, 3>{100, 100, 2}));
  EXPECT_EQ(v.channels, 3);
  EXPECT_EQ(v.type, VoxelType::kU8);
  EXPECT_EQ(Sum(v), 7650000.0);
}

}  // namespace
}  // namespace zc::volume
