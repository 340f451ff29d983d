#include "common/volume/nrrd_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/volume/io.h"
#include "tests/support/test_volumes.h"

namespace zc::volume {
namespace {

using ::testing::HasSubstr;
using namespace zc::volume::testing;

std::vector<uint8_t> Concat(const std::string& header, const std::vector<uint8_t>& data) {
  std::vector<uint8_t> out(header.begin(), header.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

TEST(NrrdIo, RoundTripEveryType) {
  ScratchDir dir;
  for (const Layout& l : AllLayouts()) {
    SCOPED_TRACE(l.name);
    Volume v = MakeVolume(l.type, l.channels);
    if (l.channels == 1) {
      v.rescale_slope = 0.5;
      v.rescale_intercept = -7.25;
    }
    const std::string path = dir.File(std::string(l.name) + ".nrrd");
    WriteVolume(v, path);
    const Volume back = ReadVolume(path);
    ExpectSameVoxels(v, back);
    ExpectSameGeometry(v, back);
    EXPECT_EQ(back.rescale_slope, v.rescale_slope);
    EXPECT_EQ(back.rescale_intercept, v.rescale_intercept);
    EXPECT_FALSE(back.has_orientation);
  }
}

TEST(NrrdIo, RoundTripKeepsOrientation) {
  ScratchDir dir;
  for (int channels : {1, 3}) {
    Volume v = MakeVolume(VoxelType::kU8, channels);
    v.has_orientation = true;
    v.orientation = {0, 0, 2.0, 10, -0.5, 0, 0, 20, 0, 1.25, 0, -30, 0, 0, 0, 1};
    const std::string path = dir.File("o.nrrd");
    WriteVolume(v, path);
    const Volume back = ReadVolume(path);
    ExpectSameVoxels(v, back);
    EXPECT_NEAR(back.spacing[0], 0.5, 1e-12);
    EXPECT_NEAR(back.spacing[1], 1.25, 1e-12);
    EXPECT_NEAR(back.spacing[2], 2.0, 1e-12);
    ASSERT_TRUE(back.has_orientation);
    for (int i = 0; i < 16; ++i) EXPECT_NEAR(back.orientation[i], v.orientation[i], 1e-12);
  }
}

TEST(NrrdIo, DetachedRawBigEndianWithAliasType) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kI16);
  fs::create_directories(dir.path() / "data");
  WriteBytes(dir.File("data/vol.raw"), BigEndian(v.data, 2));
  WriteText(dir.File("vol.nhdr"),
            "NRRD0004\n# comment\ntype: signed short int\ndimension: 3\nsizes: 5 4 3\n"
            "spacings: 0.5 1.25 2\nendian: big\nencoding: raw\ndata file: data/vol.raw\n");
  const Volume back = ReadVolume(dir.File("vol.nhdr"));
  ExpectSameVoxels(v, back);
  ExpectSameGeometry(v, back);
}

TEST(NrrdIo, DetachedGzip) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU16);
  WriteBytes(dir.File("vol.raw.gz"), Gzip(v.data));
  WriteText(dir.File("vol.nhdr"),
            "NRRD0005\ntype: unsigned short\ndimension: 3\nsizes: 5 4 3\n"
            "spacings: 0.5 1.25 2\nendian: little\nencoding: gzip\ndatafile: vol.raw.gz\n");
  const Volume back = ReadVolume(dir.File("vol.nhdr"));
  ExpectSameVoxels(v, back);
}

TEST(NrrdIo, AttachedGzipFloatAndRgb) {
  ScratchDir dir;
  const Volume f = MakeVolume(VoxelType::kF32);
  WriteBytes(dir.File("f.nrrd"),
             Concat("NRRD0004\ntype: float\ndimension: 3\nsizes: 5 4 3\nendian: little\n"
                    "encoding: gz\nspace directions: (0.5,0,0) (0,1.25,0) (0,0,2)\n\n",
                    Gzip(f.data)));
  Volume back = ReadVolume(dir.File("f.nrrd"));
  ExpectSameVoxels(f, back);
  ExpectSameGeometry(f, back);

  const Volume rgb = MakeVolume(VoxelType::kU8, 3);
  WriteBytes(dir.File("rgb.nrrd"),
             Concat("NRRD0004\ntype: uchar\ndimension: 4\nsizes: 3 5 4 3\n"
                    "kinds: RGB-color domain domain domain\nspacings: nan 0.5 1.25 2\n"
                    "encoding: gzip\n\n",
                    Gzip(rgb.data)));
  back = ReadVolume(dir.File("rgb.nrrd"));
  ExpectSameVoxels(rgb, back);
  ExpectSameGeometry(rgb, back);
}

TEST(NrrdIo, TypeAliasesAndConversions) {
  ScratchDir dir;
  struct Case {
    const char* type;
    VoxelType expect;
    std::vector<uint8_t> bytes;  // 2 little-endian samples
  };
  const std::vector<Case> cases = {
      {"uint8_t", VoxelType::kU8, {7, 200}},
      {"unsigned char", VoxelType::kU8, {7, 200}},
      {"int16", VoxelType::kI16, {0x01, 0x80, 0xff, 0x7f}},
      {"ushort", VoxelType::kU16, {0x01, 0x80, 0xff, 0xff}},
      {"signed char", VoxelType::kI16, {0xff, 0x7f}},  // int8 widened
      {"int", VoxelType::kI16, {0xff, 0xff, 0xff, 0xff, 3, 0, 0, 0}},
      {"uint", VoxelType::kU16, {1, 0, 0, 0, 0xff, 0xff, 0, 0}},
      {"int32", VoxelType::kF32, {0, 0, 1, 0, 3, 0, 0, 0}},  // 65536 needs float
      {"double", VoxelType::kF32, {0, 0, 0, 0, 0, 0, 0xf0, 0x3f, 0, 0, 0, 0, 0, 0, 0, 0xc0}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.type);
    WriteBytes(dir.File("t.nrrd"),
               Concat(std::string("NRRD0004\ntype: ") + c.type +
                          "\ndimension: 3\nsizes: 2 1 1\nendian: little\nencoding: raw\n\n",
                      c.bytes));
    const Volume v = ReadVolume(dir.File("t.nrrd"));
    EXPECT_EQ(v.type, c.expect);
    EXPECT_EQ(v.VoxelCount(), 2);
  }
  // Spot-check converted values.
  WriteBytes(dir.File("s.nrrd"),
             Concat("NRRD0004\ntype: signed char\ndimension: 3\nsizes: 2 1 1\nencoding: raw\n\n",
                    {0xff, 0x7f}));
  Volume v = ReadVolume(dir.File("s.nrrd"));
  EXPECT_EQ(v.StoredValue(0), -1.0);
  EXPECT_EQ(v.StoredValue(1), 127.0);
  WriteBytes(dir.File("d.nrrd"),
             Concat("NRRD0004\ntype: double\ndimension: 3\nsizes: 2 1 1\nendian: little\n"
                    "encoding: raw\n\n",
                    {0, 0, 0, 0, 0, 0, 0xf0, 0x3f, 0, 0, 0, 0, 0, 0, 0, 0xc0}));
  v = ReadVolume(dir.File("d.nrrd"));
  EXPECT_EQ(v.StoredValue(0), 1.0);
  EXPECT_EQ(v.StoredValue(1), -2.0);
}

TEST(NrrdIo, SpaceDirectionsGiveSpacingAndRasOrientation) {
  ScratchDir dir;
  WriteBytes(dir.File("lps.nrrd"),
             Concat("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\n"
                    "space: left-posterior-superior\n"
                    "space directions: (0,2,0) (3,0,0) (0,0,-4)\nspace origin: (1,2,3)\n"
                    "encoding: raw\n\n",
                    std::vector<uint8_t>(8, 5)));
  const Volume v = ReadVolume(dir.File("lps.nrrd"));
  EXPECT_DOUBLE_EQ(v.spacing[0], 2.0);
  EXPECT_DOUBLE_EQ(v.spacing[1], 3.0);
  EXPECT_DOUBLE_EQ(v.spacing[2], 4.0);
  ASSERT_TRUE(v.has_orientation);
  // LPS → RAS negates the x and y rows.
  EXPECT_DOUBLE_EQ(v.orientation[0 * 4 + 1], -3.0);
  EXPECT_DOUBLE_EQ(v.orientation[1 * 4 + 0], -2.0);
  EXPECT_DOUBLE_EQ(v.orientation[2 * 4 + 2], -4.0);
  EXPECT_DOUBLE_EQ(v.orientation[0 * 4 + 3], -1.0);
  EXPECT_DOUBLE_EQ(v.orientation[1 * 4 + 3], -2.0);
  EXPECT_DOUBLE_EQ(v.orientation[2 * 4 + 3], 3.0);
}

TEST(NrrdIo, ByteSkipAndLineSkip) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU8);
  std::vector<uint8_t> padded(16, 0xee);
  padded.insert(padded.end(), v.data.begin(), v.data.end());
  WriteBytes(dir.File("skip.raw"), padded);
  WriteText(dir.File("skip.nhdr"),
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n"
            "byte skip: 16\ndata file: skip.raw\n");
  ExpectSameVoxels(v, ReadVolume(dir.File("skip.nhdr")));

  WriteText(dir.File("end.nhdr"),
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n"
            "byte skip: -1\ndata file: skip.raw\n");
  ExpectSameVoxels(v, ReadVolume(dir.File("end.nhdr")));

  std::vector<uint8_t> lines = {'a', '\n', 'b', 'c', '\n'};
  lines.insert(lines.end(), v.data.begin(), v.data.end());
  WriteBytes(dir.File("lines.raw"), lines);
  WriteText(dir.File("lines.nhdr"),
            "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n"
            "line skip: 2\ndata file: lines.raw\n");
  ExpectSameVoxels(v, ReadVolume(dir.File("lines.nhdr")));
}

TEST(NrrdIo, BadTypeFieldIsNamed) {
  ScratchDir dir;
  const std::string path = dir.File("complex.nrrd");
  WriteBytes(path, Concat("NRRD0004\ntype: complex\ndimension: 3\nsizes: 2 2 2\n"
                          "encoding: raw\n\n",
                          std::vector<uint8_t>(64, 0)));
  const std::string msg = ErrorOf([&] { ReadVolume(path); });
  EXPECT_THAT(msg, HasSubstr(path));
  EXPECT_THAT(msg, HasSubstr("'type'"));
  EXPECT_THAT(msg, HasSubstr("complex"));
}

TEST(NrrdIo, TruncatedRawAndGzipData) {
  ScratchDir dir;
  const std::string raw = dir.File("short.nrrd");
  WriteBytes(raw, Concat("NRRD0004\ntype: ushort\ndimension: 3\nsizes: 4 4 4\nendian: little\n"
                         "encoding: raw\n\n",
                         std::vector<uint8_t>(100, 1)));
  std::string msg = ErrorOf([&] { ReadVolume(raw); });
  EXPECT_THAT(msg, HasSubstr(raw));
  EXPECT_THAT(msg, HasSubstr("truncated"));
  EXPECT_THAT(msg, HasSubstr("128"));

  const std::string gz = dir.File("short_gz.nrrd");
  WriteBytes(gz, Concat("NRRD0004\ntype: ushort\ndimension: 3\nsizes: 4 4 4\nendian: little\n"
                        "encoding: gzip\n\n",
                        Gzip(std::vector<uint8_t>(100, 1))));
  msg = ErrorOf([&] { ReadVolume(gz); });
  EXPECT_THAT(msg, HasSubstr(gz));
  EXPECT_THAT(msg, HasSubstr("truncated"));

  // A gzip stream cut in half.
  std::vector<uint8_t> cut = Gzip(MakeVolume(VoxelType::kU16, 1, {16, 16, 16}).data);
  cut.resize(cut.size() / 2);
  const std::string half = dir.File("half.nrrd");
  WriteBytes(half, Concat("NRRD0004\ntype: ushort\ndimension: 3\nsizes: 16 16 16\n"
                          "endian: little\nencoding: gzip\n\n",
                          cut));
  msg = ErrorOf([&] { ReadVolume(half); });
  EXPECT_THAT(msg, HasSubstr(half));
}

TEST(NrrdIo, MalformedHeadersAreNamed) {
  ScratchDir dir;
  struct Case {
    std::string header;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"P5\n4 4\n255\n", "not a NRRD"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nencoding: raw\n\n", "sizes"},
      {"NRRD0004\ntype: uchar\nsizes: 2 2 2\nencoding: raw\n\n", "dimension"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2\nencoding: raw\n\n", "sizes"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 0 2\nencoding: raw\n\n", "sizes"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n\n", "bzip2"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nendian: middle\nencoding: raw\n\n",
       "endian"},
      {"NRRD0004\ntype: uchar\ndimension: 5\nsizes: 2 2 2 2 2\nencoding: raw\n\n", "dimension"},
      {"NRRD0004\ntype: ushort\ndimension: 4\nsizes: 3 2 2 2\nencoding: raw\n\n", "RGB"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 0 1\nencoding: raw\n\n",
       "spacings"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
       "data file: missing.raw\n\n",
       "missing.raw"},
      {"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2147483648 2147483648 2147483648\n"
       "encoding: raw\n\n",
       "overflow"},
  };
  const std::string path = dir.File("bad.nrrd");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.header);
    WriteBytes(path, Concat(c.header, std::vector<uint8_t>(8, 0)));
    const std::string msg = ErrorOf([&] { ReadVolume(path); });
    EXPECT_THAT(msg, HasSubstr(c.expect));
    if (std::string(c.expect) != "missing.raw") {
      EXPECT_THAT(msg, HasSubstr("bad.nrrd"));
    }
  }
}

TEST(NrrdIo, CorruptOrCutFilesNeverCrash) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU16);
  const std::string header =
      "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 5 4 3\nspacings: 1 1 1\n"
      "endian: little\nencoding: gzip\n\n";
  const std::vector<uint8_t> good = Concat(header, Gzip(v.data));
  const std::string path = dir.File("c.nrrd");
  for (size_t n = 0; n < good.size(); n += 3) {
    WriteBytes(path, std::vector<uint8_t>(good.begin(), good.begin() + static_cast<long>(n)));
    EXPECT_THROW(ReadVolume(path), Error) << "cut at " << n;
  }
  std::mt19937 rng(99);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<uint8_t> bad = good;
    for (int k = 0; k < 3; ++k)
      bad[rng() % bad.size()] = static_cast<uint8_t>("0123456789 :-\n"[rng() % 15]);
    WriteBytes(path, bad);
    try {
      const Volume back = ReadVolume(path);
      EXPECT_EQ(back.data.size(), back.ByteSize());
    } catch (const Error&) {
    }
  }
}

}  // namespace
}  // namespace zc::volume
