#include "common/volume/metaimage_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include "common/volume/io.h"
#include "tests/volume/test_volumes.h"

namespace zc::volume {
namespace {

using ::testing::HasSubstr;
using namespace zc::volume::testing;

std::vector<uint8_t> Bytes(const std::string& s) {
  return {s.begin(), s.end()};
}
std::vector<uint8_t> Join(std::vector<uint8_t> a, const std::vector<uint8_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}
std::vector<uint8_t> Zlib(const std::vector<uint8_t>& in) {
  uLongf n = compressBound(static_cast<uLong>(in.size()));
  std::vector<uint8_t> out(n);
  EXPECT_EQ(compress(out.data(), &n, in.data(), static_cast<uLong>(in.size())), Z_OK);
  out.resize(n);
  return out;
}

const char* kHead =
    "ObjectType = Image\nNDims = 3\nDimSize = 5 4 3\nElementType = MET_SHORT\n"
    "ElementSpacing = 0.5 1.25 2\n";

TEST(MetaImageIo, AttachedDetachedAndZlib) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kI16);
  WriteBytes(dir.File("a.mha"),
             Join(Bytes(std::string(kHead) + "ElementDataFile = LOCAL\n"), v.data));
  WriteBytes(dir.File("b.raw"), v.data);
  WriteText(dir.File("b.mhd"), std::string(kHead) + "ElementDataFile = b.raw\n");
  const auto packed = Zlib(v.data);
  WriteBytes(dir.File("c.mha"),
             Join(Bytes(std::string(kHead) + "CompressedData = True\nCompressedDataSize = " +
                        std::to_string(packed.size()) + "\nElementDataFile = LOCAL\n"),
                  packed));
  WriteBytes(dir.File("d.mha"), Join(Bytes(std::string(kHead) + "BinaryDataByteOrderMSB = True\n"
                                                                "ElementDataFile = LOCAL\n"),
                                     BigEndian(v.data, 2)));
  for (const char* name : {"a.mha", "b.mhd", "c.mha", "d.mha"}) {
    SCOPED_TRACE(name);
    const Volume back = ReadVolume(dir.File(name));
    ExpectSameVoxels(v, back);
    ExpectSameGeometry(v, back);
    EXPECT_FALSE(back.has_orientation) << "no orientation keys: no claim";
  }
}

TEST(MetaImageIo, TransformMatrixIsLpsAndBecomesRas) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU8);
  // ITK's identity direction (LPS world) with an origin: RAS columns −x, −y, +z.
  WriteBytes(dir.File("i.mha"),
             Join(Bytes("NDims = 3\nDimSize = 5 4 3\nElementType = MET_UCHAR\n"
                        "ElementSpacing = 0.5 1.25 2\nOffset = 10 20 30\n"
                        "TransformMatrix = 1 0 0 0 1 0 0 0 1\nAnatomicalOrientation = RAI\n"
                        "ElementDataFile = LOCAL\n"),
                  v.data));
  const Volume a = ReadVolume(dir.File("i.mha"));
  EXPECT_EQ(a.orientation_source, OrientationSource::kMetaImage);
  EXPECT_EQ(OrientationLetters(a.orientation), "LPS");
  EXPECT_DOUBLE_EQ(a.orientation[0], -0.5);
  EXPECT_DOUBLE_EQ(a.orientation[3], -10.0);
  EXPECT_DOUBLE_EQ(a.orientation[7], -20.0);
  EXPECT_DOUBLE_EQ(a.orientation[11], 30.0);
  EXPECT_TRUE(a.notices.empty()) << a.notices[0];
  // Index axis 0 along LPS +y (posterior), axis 1 along LPS +x (left): "PLS".
  WriteBytes(dir.File("p.mha"),
             Join(Bytes("NDims = 3\nDimSize = 5 4 3\nElementType = MET_UCHAR\n"
                        "TransformMatrix = 0 1 0 1 0 0 0 0 1\nElementDataFile = LOCAL\n"),
                  v.data));
  EXPECT_EQ(OrientationLetters(ReadVolume(dir.File("p.mha")).orientation), "PLS");
  // Only AnatomicalOrientation: ITK's letters say where each axis comes from.
  WriteBytes(dir.File("o.mha"),
             Join(Bytes("NDims = 3\nDimSize = 5 4 3\nElementType = MET_UCHAR\n"
                        "AnatomicalOrientation = LPI\nElementDataFile = LOCAL\n"),
                  v.data));
  EXPECT_EQ(OrientationLetters(ReadVolume(dir.File("o.mha")).orientation), "RAS");
  // Sheared: refused.
  WriteBytes(dir.File("s.mha"),
             Join(Bytes("NDims = 3\nDimSize = 5 4 3\nElementType = MET_UCHAR\n"
                        "TransformMatrix = 1 0 0 0.5 0.8 0 0 0 1\nElementDataFile = LOCAL\n"),
                  v.data));
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.File("s.mha")); }), HasSubstr("sheared"));
}

TEST(MetaImageIo, FourDimensionsAndConversions) {
  ScratchDir dir;
  const Volume v = MakeVolume(VoxelType::kU8);
  std::vector<uint8_t> ints;
  for (int t = 0; t < 2; ++t)
    for (uint8_t b : v.data) {
      const int32_t x = t * 100000 + b;
      const auto* p = reinterpret_cast<const uint8_t*>(&x);
      ints.insert(ints.end(), p, p + 4);
    }
  WriteBytes(dir.File("t.mha"), Join(Bytes("NDims = 4\nDimSize = 5 4 3 2\nElementType = MET_INT\n"
                                           "ElementDataFile = LOCAL\n"),
                                     ints));
  const Volume first = ReadVolume(dir.File("t.mha"));
  EXPECT_EQ(first.type, VoxelType::kU16);
  EXPECT_THAT(first.notices, ::testing::Contains(HasSubstr("int32 stored as u16, exactly")));
  EXPECT_THAT(first.notices, ::testing::Contains(HasSubstr("holds 2 volumes")));
  RawOptions o;
  o.volume_index = 1;
  const Volume second = ReadVolume(dir.File("t.mha"), o);
  EXPECT_EQ(second.type, VoxelType::kF32);
  EXPECT_EQ(second.StoredValue(3), 100000.0 + v.data[3]);
  EXPECT_THAT(second.notices, ::testing::Contains(HasSubstr("stored as f32")));
}

TEST(MetaImageIo, BadHeadersAreNamed) {
  ScratchDir dir;
  const std::vector<uint8_t> data(5 * 4 * 3, 7);
  struct Case {
    std::string header;
    const char* expect;
  };
  const std::vector<Case> cases = {
      {"NDims = 3\nDimSize = 5 0 3\nElementType = MET_UCHAR\n", "DimSize"},
      {"NDims = 3\nDimSize = 5 -4 3\nElementType = MET_UCHAR\n", "DimSize"},
      {"NDims = 3\nDimSize = 5 4\nElementType = MET_UCHAR\n", "DimSize"},
      {"NDims = 3\nDimSize = 3000000 3000000 3000000\nElementType = MET_UCHAR\n", "overflow"},
      {"NDims = 9\nDimSize = 5 4 3\nElementType = MET_UCHAR\n", "NDims"},
      {"NDims = 3\nDimSize = 5 4 3\nElementType = MET_LONG_LONG\n", "ElementType"},
      {"NDims = 3\nDimSize = 5 4 3\nElementType = MET_UCHAR\nHeaderSize = 100000\n", "truncated"},
      {"NDims = 3\nDimSize = 5 4 3\nElementType = MET_UCHAR\nElementSpacing = 1 0 1\n",
       "ElementSpacing"},
      {"NDims = 3\nDimSize = 5 4 3\nElementType = MET_UCHAR\nCompressedData = True\n", "zlib"},
      {"NDims = 3\nDimSize = 5 4 3\nElementType = MET_UCHAR\nElementDataFile = LIST\n",
       "several files"},
      {"NDims = 3\nElementType = MET_UCHAR\n", "DimSize"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.header);
    const std::string path = dir.File("bad.mha");
    std::string header = c.header;
    if (header.find("ElementDataFile") == std::string::npos) header += "ElementDataFile = LOCAL\n";
    WriteBytes(path, Join(Bytes(header), data));
    const std::string msg = ErrorOf([&] { ReadVolume(path); });
    EXPECT_THAT(msg, HasSubstr("bad.mha"));
    EXPECT_THAT(msg, HasSubstr(c.expect));
  }
}

}  // namespace
}  // namespace zc::volume
