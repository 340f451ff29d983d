#include "common/volume/io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/test_volumes.h"

namespace zc::volume {
namespace {

using ::testing::HasSubstr;
using namespace zc::volume::testing;

TEST(VolumeIo, WriteAndReadEveryFormatByExtension) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kI16, 1, {7, 6, 5});
  for (const char* ext : {".raw", ".nrrd", ".nii", ".nii.gz", ".NII"}) {
    SCOPED_TRACE(ext);
    const std::string path = dir.File(std::string("v") + ext);
    WriteVolume(v, path);
    const Volume back = ReadVolume(path);
    ExpectSameVoxels(v, back);
    ExpectSameGeometry(v, back);
  }
}

TEST(VolumeIo, WritesAreAtomic) {
  ScratchDir dir;
  WriteVolume(MakeVolume(VoxelType::kU8), dir.File("a.nii.gz"));
  WriteVolume(MakeVolume(VoxelType::kU8), dir.File("a.nrrd"));
  size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    EXPECT_THAT(entry.path().string(), ::testing::Not(HasSubstr(".tmp-")));
    ++files;
  }
  EXPECT_EQ(files, 2u);
  const std::string msg =
      ErrorOf([&] { WriteVolume(MakeVolume(VoxelType::kU8), dir.File("no/such/dir/a.nrrd")); });
  EXPECT_THAT(msg, HasSubstr("no/such/dir"));
}

TEST(VolumeIo, UnknownOutputExtension) {
  ScratchDir dir;
  const std::string msg =
      ErrorOf([&] { WriteVolume(MakeVolume(VoxelType::kU8), dir.File("v.vtk")); });
  EXPECT_THAT(msg, HasSubstr("v.vtk"));
  EXPECT_THAT(msg, HasSubstr(".nrrd"));
}

TEST(VolumeIo, NonexistentPathIsNamed) {
  for (const char* path : {"/nonexistent/zc/head.nii.gz", "/nonexistent/zc/head.nrrd",
                           "/nonexistent/zc/head.raw", "/nonexistent/zc/dir/"}) {
    SCOPED_TRACE(path);
    const std::string msg = ErrorOf([&] { ReadVolume(path); });
    EXPECT_THAT(msg, HasSubstr(path));
  }
}

TEST(VolumeIo, EmptyDirectoryIsRefused) {
  ScratchDir dir;
  const std::string msg = ErrorOf([&] { ReadVolume(dir.path().string()); });
  EXPECT_THAT(msg, HasSubstr(dir.path().string()));
  EXPECT_THAT(msg, HasSubstr("no volume"));
}

TEST(VolumeIo, RefusesNonVolumeFiles) {
  ScratchDir dir;
  WriteText(dir.File("a.zcv"), "ZCV");
  WriteText(dir.File("b.png"), "PNG");
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("a.zcv")); }), HasSubstr("a.zcv"));
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("b.png")); }), HasSubstr("directory of slices"));
}

TEST(VolumeIo, RealColinHeadThroughEveryWriter) {
  const std::string path = std::string(ZC_MRICRON_DIR) + "/ch2.nii.gz";
  if (!fs::exists(path)) GTEST_SKIP() << "mricron-data not installed (" << path << " missing)";
  const Volume v = ReadVolume(path);
  ASSERT_EQ(v.dims, (std::array<int64_t, 3>{181, 217, 181}));
  ScratchDir dir;
  for (const char* ext : {".raw", ".nrrd", ".nii.gz"}) {
    SCOPED_TRACE(ext);
    const std::string out = dir.File(std::string("ch2") + ext);
    WriteVolume(v, out);
    ExpectSameVoxels(v, ReadVolume(out));
  }
}

}  // namespace
}  // namespace zc::volume
