// Spacings no grid has (1e300, 1e308, FLT_MAX) in every header format that can carry them:
// each is a zc::Error naming the file and the spacing, never an abort later on a renderer check
// (issue 23, item 3: such files once compressed and then aborted the master and local renders).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "common/volume/io.h"
#include "tests/support/test_volumes.h"

namespace zc::volume {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using namespace zc::volume::testing;

const std::vector<uint8_t> kVoxels(4 * 3 * 2, 7);

std::string Nrrd(const std::string& geometry) {
  return "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n" + geometry + "\n\n" +
         std::string(kVoxels.begin(), kVoxels.end());
}

std::string MetaImage(const std::string& geometry) {
  return "NDims = 3\nDimSize = 4 3 2\nElementType = MET_UCHAR\n" + geometry +
         "ElementDataFile = LOCAL\n" + std::string(kVoxels.begin(), kVoxels.end());
}

template <typename T>
void Put(std::vector<uint8_t>& b, size_t at, T x) {
  std::memcpy(&b[at], &x, sizeof x);
}

// NIfTI-2 (double pixdim and srow: the only NIfTI that holds 1e300), little-endian, uint8.
std::vector<uint8_t> Nifti2(double pixdim_x, double srow_x) {
  std::vector<uint8_t> h(544, 0);
  Put(h, 0, int32_t{540});
  std::memcpy(&h[4], "n+2\0\r\n\032\n", 8);
  Put(h, 12, int16_t{2});  // datatype uint8
  Put(h, 14, int16_t{8});  // bitpix
  const int64_t dim[8] = {3, 4, 3, 2, 1, 1, 1, 1};
  for (size_t i = 0; i < 8; ++i) Put(h, 16 + 8 * i, dim[i]);
  const double pixdim[8] = {1, pixdim_x, 1, 1, 1, 1, 1, 1};
  for (size_t i = 0; i < 8; ++i) Put(h, 104 + 8 * i, pixdim[i]);
  Put(h, 168, int64_t{544});  // vox_offset
  if (srow_x != 0) {
    Put(h, 348, int32_t{1});  // sform_code
    const double srow[12] = {srow_x, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    for (size_t i = 0; i < 12; ++i) Put(h, 400 + 8 * i, srow[i]);
  }
  h.insert(h.end(), kVoxels.begin(), kVoxels.end());
  return h;
}

// NIfTI-1 with float fields: FLT_MAX is its largest spacing.
std::vector<uint8_t> Nifti1(float pixdim_x) {
  std::vector<uint8_t> h(352, 0);
  Put(h, 0, int32_t{348});
  const int16_t dim[8] = {3, 4, 3, 2, 1, 1, 1, 1};
  for (size_t i = 0; i < 8; ++i) Put(h, 40 + 2 * i, dim[i]);
  Put(h, 70, int16_t{2});
  Put(h, 72, int16_t{8});
  const float pixdim[8] = {1, pixdim_x, 1, 1, 1, 1, 1, 1};
  for (size_t i = 0; i < 8; ++i) Put(h, 76 + 4 * i, pixdim[i]);
  Put(h, 108, 352.0f);
  std::memcpy(&h[344], "n+1\0", 4);
  h.insert(h.end(), kVoxels.begin(), kVoxels.end());
  return h;
}

TEST(ExtremeSpacing, EveryFormatRefusesItNamingTheFileAndTheSpacing) {
  ScratchDir dir;
  struct Case {
    const char* name;
    std::vector<uint8_t> bytes;
    const char* expect;
  };
  auto text = [](const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); };
  const std::vector<Case> cases = {
      {"spacings.nrrd", text(Nrrd("spacings: 1e300 1 1")), "spacing 1e+300"},
      {"directions.nrrd",
       text(Nrrd("space: right-anterior-superior\nspace directions: (1,0,0) (0,1e308,0) "
                 "(0,0,1e308)")),
       "spacing 1e+308"},
      {"tiny.nrrd", text(Nrrd("spacings: 1 1 1e-300")), "spacing along index axis 2"},
      {"pixdim.nii", Nifti2(1e300, 0), "spacing 1e+300"},
      {"sform.nii", Nifti2(1, 1e308), "spacing 1e+308"},
      {"fltmax.nii", Nifti1(std::numeric_limits<float>::max()), "spacing 3.40282347e+38"},
      {"spacing.mha", text(MetaImage("ElementSpacing = 1 1e300 1\n")), "spacing 1e+300"},
      {"matrix.mha", text(MetaImage("TransformMatrix = 1e308 0 0 0 1 0 0 0 1\n")),
       "spacing 1e+308"},
      {"sidecar.raw", kVoxels, "spacing"},
  };
  WriteText(dir.File("sidecar.raw.json"),
            R"({"dims": [4, 3, 2], "type": "u8", "spacing": [1, 1, 1e300]})");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.File(c.name);
    WriteBytes(path, c.bytes);
    EXPECT_THAT(ErrorOf([&] { ReadVolume(path); }), AllOf(HasSubstr(path), HasSubstr(c.expect)));
  }
  // The same files with an ordinary spacing read: what the cases test is the spacing alone.
  WriteText(dir.File("fine.nrrd"), Nrrd("spacings: 1e3 1 1"));
  EXPECT_DOUBLE_EQ(ReadVolume(dir.File("fine.nrrd")).spacing[0], 1e3);
  WriteBytes(dir.File("fine.nii"), Nifti2(2.5, 0));
  EXPECT_DOUBLE_EQ(ReadVolume(dir.File("fine.nii")).spacing[0], 2.5);
  WriteText(dir.File("fine.mha"), MetaImage("ElementSpacing = 1 3 1\n"));
  EXPECT_DOUBLE_EQ(ReadVolume(dir.File("fine.mha")).spacing[1], 3.0);
}

}  // namespace
}  // namespace zc::volume
