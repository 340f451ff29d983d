#include "common/volume/nifti_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/volume/io.h"
#include "tests/support/test_volumes.h"

namespace zc::volume {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using namespace zc::volume::testing;

// The NIfTI-1 header fields the tests set; the rest stay zero.
struct NiftiHeader {
  int32_t sizeof_hdr = 348;
  int16_t dim[8] = {3, 5, 4, 3, 1, 1, 1, 1};
  int16_t datatype = 2;
  int16_t bitpix = 8;
  float pixdim[8] = {1, 0.5f, 1.25f, 2, 1, 1, 1, 1};
  float vox_offset = 352;
  float scl_slope = 0, scl_inter = 0;
  int16_t qform_code = 0, sform_code = 0;
  float quatern[3] = {0, 0, 0}, qoffset[3] = {0, 0, 0};
  float srow[12] = {};
  char magic[4] = {'n', '+', '1', '\0'};
};

// Header bytes padded up to vox_offset, in either byte order.
std::vector<uint8_t> Encode(const NiftiHeader& h, bool big_endian) {
  std::vector<uint8_t> out(static_cast<size_t>(std::max(h.vox_offset, 348.0f)), 0);
  auto put = [&](size_t off, auto x) {
    std::vector<uint8_t> b(sizeof(x));
    std::memcpy(b.data(), &x, sizeof(x));
    if (big_endian) b = BigEndian(b, sizeof(x));
    std::memcpy(&out[off], b.data(), sizeof(x));
  };
  put(0, h.sizeof_hdr);
  for (size_t i = 0; i < 8; ++i) put(40 + 2 * i, h.dim[i]);
  put(70, h.datatype);
  put(72, h.bitpix);
  for (size_t i = 0; i < 8; ++i) put(76 + 4 * i, h.pixdim[i]);
  put(108, h.vox_offset);
  put(112, h.scl_slope);
  put(116, h.scl_inter);
  put(252, h.qform_code);
  put(254, h.sform_code);
  for (size_t i = 0; i < 3; ++i) put(256 + 4 * i, h.quatern[i]);
  for (size_t i = 0; i < 3; ++i) put(268 + 4 * i, h.qoffset[i]);
  for (size_t i = 0; i < 12; ++i) put(280 + 4 * i, h.srow[i]);
  std::memcpy(&out[344], h.magic, 4);
  return out;
}

std::vector<uint8_t> Join(std::vector<uint8_t> a, const std::vector<uint8_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(NiftiIo, RoundTripEveryTypeNiiAndGz) {
  ScratchDir dir;
  for (const Layout& l : AllLayouts()) {
    for (const char* ext : {".nii", ".nii.gz"}) {
      SCOPED_TRACE(std::string(l.name) + ext);
      Volume v = MakeVolume(l.type, l.channels);
      if (l.channels == 1) {
        v.rescale_slope = 2.5;
        v.rescale_intercept = -1024.0;
      }
      v.has_orientation = true;
      v.orientation = {-0.5, 0, 0, 90, 0, 1.25, 0, -126, 0, 0, 2, -72, 0, 0, 0, 1};
      const std::string path = dir.File(std::string(l.name) + ext);
      WriteVolume(v, path);
      const Volume back = ReadVolume(path);
      ExpectSameVoxels(v, back);
      ExpectSameGeometry(v, back);
      EXPECT_EQ(back.rescale_slope, v.rescale_slope);
      EXPECT_EQ(back.rescale_intercept, v.rescale_intercept);
      ASSERT_TRUE(back.has_orientation);
      for (int i = 0; i < 16; ++i)
        EXPECT_FLOAT_EQ(float(back.orientation[i]), float(v.orientation[i]));
    }
  }
}

TEST(NiftiIo, WrittenFileHasStandardLayout) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU16);
  WriteVolume(v, dir.File("a.nii"));
  const std::vector<uint8_t> bytes = ReadBytes(dir.File("a.nii"));
  ASSERT_EQ(bytes.size(), 352 + v.ByteSize());
  int32_t sizeof_hdr;
  float vox_offset;
  int16_t datatype;
  std::memcpy(&sizeof_hdr, &bytes[0], 4);
  std::memcpy(&datatype, &bytes[70], 2);
  std::memcpy(&vox_offset, &bytes[108], 4);
  EXPECT_EQ(sizeof_hdr, 348);
  EXPECT_EQ(datatype, 512);
  EXPECT_EQ(vox_offset, 352.0f);
  EXPECT_EQ(std::memcmp(&bytes[344], "n+1", 4), 0);
  EXPECT_TRUE(std::equal(v.data.begin(), v.data.end(), bytes.begin() + 352));
}

TEST(NiftiIo, BigEndianWithVoxOffsetAndScaling) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kI16);
  NiftiHeader h;
  h.datatype = 4;
  h.bitpix = 16;
  h.vox_offset = 432;  // room for an (ignored) extension
  h.scl_slope = 2.0f;
  h.scl_inter = -5.0f;
  h.pixdim[2] = -1.25f;  // negative pixdim: absolute value
  for (bool gz : {false, true}) {
    SCOPED_TRACE(gz ? "gz" : "plain");
    const std::string path = dir.File(gz ? "be.nii.gz" : "be.nii");
    std::vector<uint8_t> file = Join(Encode(h, true), BigEndian(v.data, 2));
    WriteBytes(path, gz ? Gzip(file) : file);
    const Volume back = ReadVolume(path);
    ExpectSameVoxels(v, back);
    ExpectSameGeometry(v, back);
    EXPECT_EQ(back.rescale_slope, 2.0);
    EXPECT_EQ(back.rescale_intercept, -5.0);
    // Neither sform nor qform: pixdim alone, as nifti_clib defines it, with a notice.
    EXPECT_EQ(back.orientation_source, OrientationSource::kPixdim);
    ASSERT_EQ(back.notices.size(), 1u);
    EXPECT_THAT(back.notices[0], HasSubstr("left and right may be swapped"));
  }
}

TEST(NiftiIo, SlopeZeroOrNaNMeansIdentity) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU8);
  for (float slope : {0.0f, std::numeric_limits<float>::quiet_NaN()}) {
    NiftiHeader h;
    h.scl_slope = slope;
    h.scl_inter = 100.0f;
    WriteBytes(dir.File("s.nii"), Join(Encode(h, false), v.data));
    const Volume back = ReadVolume(dir.File("s.nii"));
    EXPECT_EQ(back.rescale_slope, 1.0);
    EXPECT_EQ(back.rescale_intercept, 0.0);
  }
}

TEST(NiftiIo, OrientationFromSformThenQform) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU8);
  NiftiHeader h;
  h.sform_code = 1;
  const float srow[12] = {-0.5f, 0, 0, 90, 0, 1.25f, 0, -126, 0, 0, 2, -72};
  std::copy(srow, srow + 12, h.srow);
  WriteBytes(dir.File("s.nii"), Join(Encode(h, false), v.data));
  Volume back = ReadVolume(dir.File("s.nii"));
  ASSERT_TRUE(back.has_orientation);
  EXPECT_EQ(back.orientation[0], -0.5);
  EXPECT_EQ(back.orientation[3], 90.0);
  EXPECT_EQ(back.orientation[15], 1.0);

  // qform: 180° about z (b=c=0, d=1) flips x and y.
  NiftiHeader q;
  q.qform_code = 1;
  q.quatern[2] = 1.0f;
  q.qoffset[0] = 7.0f;
  WriteBytes(dir.File("q.nii"), Join(Encode(q, false), v.data));
  back = ReadVolume(dir.File("q.nii"));
  ASSERT_TRUE(back.has_orientation);
  EXPECT_NEAR(back.orientation[0], -0.5, 1e-6);
  EXPECT_NEAR(back.orientation[5], -1.25, 1e-6);
  EXPECT_NEAR(back.orientation[10], 2.0, 1e-6);
  EXPECT_EQ(back.orientation[3], 7.0);
}

TEST(NiftiIo, ConvertsInt8Int32Float64AndRgba) {
  ScratchDir dir;
  struct Case {
    int16_t datatype, bitpix;
    std::vector<uint8_t> bytes;  // 2 voxels, little-endian
    VoxelType type;
    int channels;
    double v0, v1;
  };
  const std::vector<Case> cases = {
      {256, 8, {0xfe, 0x05}, VoxelType::kI16, 1, -2, 5},
      {8, 32, {0xff, 0xff, 0xff, 0xff, 9, 0, 0, 0}, VoxelType::kI16, 1, -1, 9},
      {8, 32, {0, 0, 0x10, 0, 9, 0, 0, 0}, VoxelType::kF32, 1, 1048576, 9},
      {768, 32, {0xff, 0xff, 0, 0, 9, 0, 0, 0}, VoxelType::kU16, 1, 65535, 9},
      {64,
       64,
       {0, 0, 0, 0, 0, 0, 0xf8, 0x3f, 0, 0, 0, 0, 0, 0, 0x24, 0xc0},
       VoxelType::kF32,
       1,
       1.5,
       -10},
      {2304, 32, {1, 2, 3, 255, 4, 5, 6, 255}, VoxelType::kU8, 3, 1, 4},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.datatype);
    NiftiHeader h;
    h.dim[1] = 2;
    h.dim[2] = h.dim[3] = 1;
    h.datatype = c.datatype;
    h.bitpix = c.bitpix;
    WriteBytes(dir.File("c.nii"), Join(Encode(h, false), c.bytes));
    const Volume v = ReadVolume(dir.File("c.nii"));
    EXPECT_EQ(v.type, c.type);
    EXPECT_EQ(v.channels, c.channels);
    EXPECT_EQ(v.StoredValue(0), c.v0);
    EXPECT_EQ(v.StoredValue(1), c.v1);
  }
}

TEST(NiftiIo, FourDimensionalFilesReadTheChosenVolume) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU8);
  NiftiHeader h;
  h.dim[0] = 4;
  WriteBytes(dir.File("t1.nii"), Join(Encode(h, false), v.data));
  ExpectSameVoxels(v, ReadVolume(dir.File("t1.nii")));

  Volume second = v;
  for (uint8_t& b : second.data) b = static_cast<uint8_t>(255 - b);
  h.dim[4] = 2;
  for (bool gz : {false, true}) {
    SCOPED_TRACE(gz);
    const std::string path = dir.File(gz ? "t2.nii.gz" : "t2.nii");
    const auto file = Join(Encode(h, false), Join(v.data, second.data));
    WriteBytes(path, gz ? Gzip(file) : file);
    const Volume first = ReadVolume(path);
    ExpectSameVoxels(v, first);
    EXPECT_THAT(first.notices, ::testing::Contains(HasSubstr("holds 2 volumes")));
    RawOptions pick;
    pick.volume_index = 1;
    ExpectSameVoxels(second, ReadVolume(path, pick));
    pick.volume_index = 2;
    const std::string msg = ErrorOf([&] { ReadVolume(path, pick); });
    EXPECT_THAT(msg, HasSubstr("--volume-index 2"));
    EXPECT_THAT(msg, HasSubstr("holds 2 volumes"));
  }
}

TEST(NiftiIo, NiftiTwoAndAnalyzePairs) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kI16);
  // NIfTI-2: the 540-byte header (nifti2.h offsets), little-endian, an sform flipping x.
  std::vector<uint8_t> h2(544, 0);
  auto put = [&](std::vector<uint8_t>& b, size_t off, auto x) {
    std::memcpy(&b[off], &x, sizeof(x));
  };
  put(h2, 0, int32_t{540});
  std::memcpy(&h2[4], "n+2\0\r\n\032\n", 8);
  put(h2, 12, int16_t{4});   // datatype int16
  put(h2, 14, int16_t{16});  // bitpix
  const int64_t dims2[8] = {3, v.dims[0], v.dims[1], v.dims[2], 1, 1, 1, 1};
  for (size_t i = 0; i < 8; ++i) put(h2, 16 + 8 * i, dims2[i]);
  const double pix2[8] = {1, 0.5, 1.25, 2, 1, 1, 1, 1};
  for (size_t i = 0; i < 8; ++i) put(h2, 104 + 8 * i, pix2[i]);
  put(h2, 168, int64_t{544});
  put(h2, 348, int32_t{1});  // sform_code
  const double srow[12] = {-0.5, 0, 0, 10, 0, 1.25, 0, 20, 0, 0, 2, 30};
  for (size_t i = 0; i < 12; ++i) put(h2, 400 + 8 * i, srow[i]);
  WriteBytes(dir.File("two.nii"), Join(h2, v.data));
  const Volume two = ReadVolume(dir.File("two.nii"));
  ExpectSameVoxels(v, two);
  EXPECT_EQ(two.orientation_source, OrientationSource::kSform);
  EXPECT_EQ(OrientationLetters(two.orientation), "LAS");
  EXPECT_DOUBLE_EQ(two.orientation[3], 10.0);
  EXPECT_DOUBLE_EQ(two.spacing[2], 2.0);

  // Dimensions whose product overflows, and an offset past the end, are named; nothing is
  // allocated for them.
  auto bad = h2;
  const int64_t huge[4] = {3, int64_t{1} << 30, int64_t{1} << 30, int64_t{1} << 30};
  for (size_t i = 0; i < 4; ++i) put(bad, 16 + 8 * i, huge[i]);
  WriteBytes(dir.File("huge.nii"), Join(bad, v.data));
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("huge.nii")); }), HasSubstr("overflow"));
  bad = h2;
  put(bad, 168, int64_t{1} << 40);
  WriteBytes(dir.File("far.nii"), Join(bad, v.data));
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("far.nii")); }), HasSubstr("vox_offset"));
  put(bad, 168, int64_t{4096});  // past the end of the file
  WriteBytes(dir.File("past.nii"), Join(bad, v.data));
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("past.nii")); }), HasSubstr("truncated"));
  bad = h2;
  put(bad, 12, int16_t{1536});  // float128
  WriteBytes(dir.File("f128.nii"), Join(bad, v.data));
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("f128.nii")); }), HasSubstr("datatype 1536"));

  // Analyze 7.5: a 348-byte header without magic and the voxels in .img.
  NiftiHeader h;
  h.datatype = 4;
  h.bitpix = 16;
  h.vox_offset = 0;
  std::memset(h.magic, 0, 4);
  std::vector<uint8_t> hdr = Encode(h, false);
  hdr.resize(348);
  WriteBytes(dir.File("an.hdr"), hdr);
  WriteBytes(dir.File("an.img"), v.data);
  for (const char* name : {"an.hdr", "an.img"}) {
    SCOPED_TRACE(name);
    const Volume a = ReadVolume(dir.File(name));
    ExpectSameVoxels(v, a);
    EXPECT_EQ(a.orientation_source, OrientationSource::kPixdim);
    EXPECT_THAT(a.notices, ::testing::Contains(HasSubstr("Analyze")));
  }
}

TEST(NiftiIo, BadHeaderFieldsAreNamed) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU8);
  struct Case {
    NiftiHeader h;
    const char* expect;
  };
  std::vector<Case> cases;
  NiftiHeader h;
  h.sizeof_hdr = 1234;
  cases.push_back({h, "sizeof_hdr"});
  h = {};
  h.sizeof_hdr = 540;  // a NIfTI-2 size on a NIfTI-1 layout: garbage fields
  cases.push_back({h, "NIfTI"});
  h = {};
  h.datatype = 1792;
  cases.push_back({h, "datatype 1792"});
  h = {};
  h.pixdim[2] = 0.0f;
  cases.push_back({h, "pixdim[2]"});
  h = {};
  h.pixdim[3] = std::numeric_limits<float>::quiet_NaN();
  cases.push_back({h, "pixdim[3]"});
  h = {};
  h.dim[2] = -4;
  cases.push_back({h, "dim[2]"});
  h = {};
  h.dim[0] = 9;
  cases.push_back({h, "dim[0]"});
  h = {};
  h.vox_offset = 100;
  cases.push_back({h, "vox_offset"});
  h = {};
  std::memcpy(h.magic, "ni1", 4);
  cases.push_back({h, "ni1"});
  h = {};
  std::memcpy(h.magic, "abc", 4);
  cases.push_back({h, "magic"});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.expect);
    const std::string path = dir.File("bad.nii");
    WriteBytes(path, Join(Encode(c.h, false), v.data));
    const std::string msg = ErrorOf([&] { ReadVolume(path); });
    EXPECT_THAT(msg, HasSubstr(path));
    EXPECT_THAT(msg, HasSubstr(c.expect));
  }
}

// Issue 23, item 10: bitpix must agree with the datatype (0 and -8 were accepted).
TEST(NiftiIo, BitpixThatDisagreesWithTheDatatypeIsRefused) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU8);
  for (int16_t bitpix : {int16_t{0}, int16_t{-8}, int16_t{16}}) {
    SCOPED_TRACE(bitpix);
    NiftiHeader h;
    h.bitpix = bitpix;
    const std::string path = dir.File("bitpix.nii");
    WriteBytes(path, Join(Encode(h, false), v.data));
    EXPECT_THAT(ErrorOf([&] { ReadVolume(path); }),
                HasSubstr("bitpix = " + std::to_string(bitpix) +
                          " does not match datatype 2 (expected 8)"));
  }
}

// Issue 23, item 10: with vox_offset 348 the voxels were read from the extension bytes. The
// extensions between the header and vox_offset are skipped; a vox_offset inside them, or an
// extension whose size is not a multiple of 16, is refused.
TEST(NiftiIo, HeaderExtensionsAreSkippedAndNeverReadAsVoxels) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU8);
  std::vector<uint8_t> extension(32, 'x');
  const int32_t esize = 32, ecode = 6;  // NIFTI_ECODE_COMMENT
  std::memcpy(&extension[0], &esize, 4);
  std::memcpy(&extension[4], &ecode, 4);
  const std::vector<uint8_t> flag = {1, 0, 0, 0};
  auto file = [&](float vox_offset, const std::vector<uint8_t>& ext, bool big_endian) {
    NiftiHeader h;
    h.vox_offset = vox_offset;
    std::vector<uint8_t> header = Encode(h, big_endian);
    header.resize(348);
    return Join(Join(Join(header, flag), ext), v.data);
  };
  WriteBytes(dir.File("ext.nii"), file(352 + 32, extension, false));
  ExpectSameVoxels(v, ReadVolume(dir.File("ext.nii")));
  WriteBytes(dir.File("ext.nii.gz"), Gzip(file(352 + 32, extension, false)));
  ExpectSameVoxels(v, ReadVolume(dir.File("ext.nii.gz")));
  std::vector<uint8_t> swapped = extension;
  std::reverse(swapped.begin(), swapped.begin() + 4);
  std::reverse(swapped.begin() + 4, swapped.begin() + 8);
  WriteBytes(dir.File("big.nii"), file(352 + 32, swapped, true));
  ExpectSameVoxels(v, ReadVolume(dir.File("big.nii")));

  for (const auto& [vox_offset, end] : {std::pair{348.0f, 352}, std::pair{368.0f, 384}}) {
    SCOPED_TRACE(vox_offset);
    const std::string path = dir.File("inside.nii");
    WriteBytes(path, file(vox_offset, extension, false));
    EXPECT_THAT(ErrorOf([&] { ReadVolume(path); }),
                AllOf(HasSubstr(path), HasSubstr("lies inside the header extensions, which end "
                                                 "at byte " +
                                                 std::to_string(end))));
  }
  std::vector<uint8_t> odd = extension;
  odd[0] = 20;
  WriteBytes(dir.File("odd.nii"), file(352 + 32, odd, false));
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("odd.nii")); }),
              HasSubstr("header extension at byte 352 has esize 20"));
  // Without the flag, a vox_offset of 348 is the start of the voxels (some writers do that).
  NiftiHeader h;
  h.vox_offset = 348;
  std::vector<uint8_t> header = Encode(h, false);
  Volume zero_first = v;
  zero_first.data[0] = 0;
  WriteBytes(dir.File("348.nii"), Join(header, zero_first.data));
  ExpectSameVoxels(zero_first, ReadVolume(dir.File("348.nii")));
}

TEST(NiftiIo, TruncatedFilesSayTruncated) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU16);
  NiftiHeader h;
  h.datatype = 512;
  h.bitpix = 16;
  std::vector<uint8_t> file = Join(Encode(h, false), v.data);
  file.resize(file.size() - 10);
  for (bool gz : {false, true}) {
    const std::string path = dir.File(gz ? "cut.nii.gz" : "cut.nii");
    WriteBytes(path, gz ? Gzip(file) : file);
    const std::string msg = ErrorOf([&] { ReadVolume(path); });
    EXPECT_THAT(msg, HasSubstr(path));
    EXPECT_THAT(msg, HasSubstr("truncated"));
    EXPECT_THAT(msg, HasSubstr(std::to_string(v.ByteSize())));
  }
  // Shorter than the header itself.
  WriteBytes(dir.File("tiny.nii"), std::vector<uint8_t>(100, 0));
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("tiny.nii")); }), HasSubstr("truncated"));
  // A gzip stream cut in the middle.
  std::vector<uint8_t> gz = Gzip(Join(Encode(h, false), v.data));
  gz.resize(gz.size() / 2);
  WriteBytes(dir.File("half.nii.gz"), gz);
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("half.nii.gz")); }), HasSubstr("half.nii.gz"));
}

TEST(NiftiIo, RefusesNaNFloatVoxels) {
  ScratchDir dir;
  Volume v = MakeVolume(VoxelType::kF32);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&v.data[4 * 7], &nan, 4);
  NiftiHeader h;
  h.datatype = 16;
  h.bitpix = 32;
  WriteBytes(dir.File("nan.nii"), Join(Encode(h, false), v.data));
  const std::string msg = ErrorOf([&] { ReadVolume(dir.File("nan.nii")); });
  EXPECT_THAT(msg, HasSubstr("nan.nii"));
  EXPECT_THAT(msg, HasSubstr("NaN"));
}

TEST(NiftiIo, WriterRefusesDimensionsBeyondInt16) {
  ScratchDir dir;
  Volume v = MakeVolume(VoxelType::kU8, 1, {40000, 1, 1});
  const std::string msg = ErrorOf([&] { WriteVolume(v, dir.File("wide.nii")); });
  EXPECT_THAT(msg, HasSubstr("32767"));
  EXPECT_FALSE(fs::exists(dir.File("wide.nii")));
}

TEST(NiftiIo, CorruptOrCutFilesNeverCrash) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kI16);
  NiftiHeader h;
  h.datatype = 4;
  h.bitpix = 16;
  const std::vector<uint8_t> good = Join(Encode(h, false), v.data);
  const std::string path = dir.File("c.nii");
  for (size_t n = 0; n < good.size(); n += 7) {  // every cut point (stride 7) is refused
    WriteBytes(path, std::vector<uint8_t>(good.begin(), good.begin() + static_cast<long>(n)));
    EXPECT_THROW(ReadVolume(path), Error) << "cut at " << n;
  }
  std::mt19937 rng(1234);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint8_t> bad = good;
    for (int k = 0; k < 4; ++k) bad[rng() % 352] = static_cast<uint8_t>(rng());
    WriteBytes(path, trial % 2 ? Gzip(bad) : bad);
    try {
      const Volume back = ReadVolume(path);
      EXPECT_EQ(back.data.size(), back.ByteSize());
    } catch (const Error&) {
    }
  }
}

TEST(NiftiIo, RealColinHead) {
  const std::string path = std::string(ZC_MRICRON_DIR) + "/ch2.nii.gz";
  if (!fs::exists(path)) GTEST_SKIP() << "mricron-data not installed (" << path << " missing)";
  const Volume v = ReadVolume(path);
  EXPECT_EQ(v.dims, (std::array<int64_t, 3>{181, 217, 181}));
  EXPECT_EQ(v.type, VoxelType::kU8);
  EXPECT_EQ(v.channels, 1);
  for (double s : v.spacing) EXPECT_NEAR(s, 1.0, 1e-6);
  const ValueRange r = StoredRange(v);
  EXPECT_GE(r.min, 0.0);
  EXPECT_LE(r.max, 254.0);
  EXPECT_GT(r.max, 100.0);  // a real head, not an empty volume
}

}  // namespace
}  // namespace zc::volume
