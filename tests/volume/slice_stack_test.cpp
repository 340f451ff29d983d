#include "common/volume/slice_stack.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/image/image_io.h"
#include "common/volume/io.h"
#include "tests/volume/test_volumes.h"

namespace zc::volume {
namespace {

using ::testing::HasSubstr;
using namespace zc::volume::testing;

// A w×h slice whose sample (x, y, c) is `seed + x + 3y + 7c` (wrapped to the bit depth).
image::Image2D MakeSlice(int w, int h, int channels, int bits, int seed) {
  image::Image2D img;
  img.width = w;
  img.height = h;
  img.channels = channels;
  img.bits = bits;
  const size_t bytes = static_cast<size_t>(bits / 8);
  img.data.resize(static_cast<size_t>(w * h * channels) * bytes);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < channels; ++c) {
        const size_t i = static_cast<size_t>((y * w + x) * channels + c);
        const int value = seed + x + 3 * y + 7 * c;
        if (bits == 8) {
          img.data[i] = static_cast<uint8_t>(value & 0xff);
        } else {
          const auto v16 = static_cast<uint16_t>((value * 251) & 0xffff);
          std::memcpy(&img.data[2 * i], &v16, 2);
        }
      }
  return img;
}

TEST(SliceStack, EightAndSixteenBitPngAndTiff) {
  for (const char* ext : {".png", ".tif"}) {
    for (int bits : {8, 16}) {
      SCOPED_TRACE(std::string(ext) + " " + std::to_string(bits));
      ScratchDir dir;
      std::vector<image::Image2D> slices;
      for (int k = 0; k < 4; ++k) {
        slices.push_back(MakeSlice(6, 5, 1, bits, 10 * k));
        image::WriteImage2D(dir.File(Cat("slice_", std::to_string(k), ext)), slices.back());
      }
      const Volume v = ReadVolume(dir.path().string());
      EXPECT_EQ(v.dims, (std::array<int64_t, 3>{6, 5, 4}));
      EXPECT_EQ(v.type, bits == 8 ? VoxelType::kU8 : VoxelType::kU16);
      EXPECT_EQ(v.channels, 1);
      const size_t slice_bytes = slices[0].data.size();
      for (size_t k = 0; k < 4; ++k)
        EXPECT_TRUE(std::equal(slices[k].data.begin(), slices[k].data.end(),
                               v.data.begin() + static_cast<std::ptrdiff_t>(k * slice_bytes)))
            << "slice " << k;
    }
  }
}

TEST(SliceStack, NaturalSortOrder) {
  ScratchDir dir;
  for (int n : {10, 2, 1}) {
    image::Image2D img = MakeSlice(3, 2, 1, 8, 0);
    std::fill(img.data.begin(), img.data.end(), static_cast<uint8_t>(n));
    image::WriteImage2D(dir.File(std::to_string(n) + ".png"), img);
  }
  WriteText(dir.File("notes.txt"), "not a slice");
  WriteText(dir.File(".hidden.png"), "not a slice either");
  const auto files = ListSliceFiles(dir.path().string());
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(fs::path(files[0]).filename(), "1.png");
  EXPECT_EQ(fs::path(files[1]).filename(), "2.png");
  EXPECT_EQ(fs::path(files[2]).filename(), "10.png");
  const Volume v = ReadVolume(dir.path().string());
  EXPECT_EQ(v.StoredValue(v.Index(0, 0, 0)), 1.0);
  EXPECT_EQ(v.StoredValue(v.Index(0, 0, 1)), 2.0);
  EXPECT_EQ(v.StoredValue(v.Index(2, 1, 2)), 10.0);
}

TEST(SliceStack, RgbKeepsColourAndDropsAlpha) {
  for (int channels : {3, 4}) {
    SCOPED_TRACE(channels);
    ScratchDir dir;
    std::vector<image::Image2D> slices;
    for (int k = 0; k < 2; ++k) {
      slices.push_back(MakeSlice(4, 3, channels, 8, 40 * k));
      image::WriteImage2D(dir.File(Cat("c", std::to_string(k), ".tiff")), slices.back());
    }
    const Volume v = ReadVolume(dir.path().string());
    EXPECT_EQ(v.channels, 3);
    EXPECT_EQ(v.type, VoxelType::kU8);
    for (int k = 0; k < 2; ++k)
      for (int i = 0; i < 12; ++i)
        for (int c = 0; c < 3; ++c)
          EXPECT_EQ(v.StoredValue(k * 12 + i, c),
                    slices[static_cast<size_t>(k)].data[static_cast<size_t>(i * channels + c)]);
  }
}

TEST(SliceStack, GrayAlphaBecomesGray) {
  ScratchDir dir;
  const image::Image2D img = MakeSlice(4, 3, 2, 8, 5);
  image::WriteImage2D(dir.File("a.png"), img);
  const Volume v = ReadVolume(dir.path().string());
  EXPECT_EQ(v.channels, 1);
  EXPECT_EQ(v.StoredValue(1), img.data[2]);
}

TEST(SliceStack, MismatchedSliceIsNamed) {
  ScratchDir dir;
  image::WriteImage2D(dir.File("s1.png"), MakeSlice(4, 4, 1, 8, 0));
  image::WriteImage2D(dir.File("s2.png"), MakeSlice(4, 4, 1, 8, 0));
  image::WriteImage2D(dir.File("s3.png"), MakeSlice(4, 5, 1, 8, 0));
  image::WriteImage2D(dir.File("s4.png"), MakeSlice(4, 5, 1, 8, 0));
  std::string msg = ErrorOf([&] { ReadVolume(dir.path().string()); });
  EXPECT_THAT(msg, HasSubstr("s3.png"));
  EXPECT_THAT(msg, HasSubstr("4x5"));
  EXPECT_THAT(msg, HasSubstr("s1.png"));

  ScratchDir bits;
  image::WriteImage2D(bits.File("a1.png"), MakeSlice(4, 4, 1, 8, 0));
  image::WriteImage2D(bits.File("a2.png"), MakeSlice(4, 4, 1, 16, 0));
  msg = ErrorOf([&] { ReadVolume(bits.path().string()); });
  EXPECT_THAT(msg, HasSubstr("a2.png"));
  EXPECT_THAT(msg, HasSubstr("16-bit"));
}

TEST(SliceStack, SixteenBitColourIsRefused) {
  ScratchDir dir;
  image::WriteImage2D(dir.File("c.png"), MakeSlice(4, 4, 3, 16, 0));
  const std::string msg = ErrorOf([&] { ReadVolume(dir.path().string()); });
  EXPECT_THAT(msg, HasSubstr("c.png"));
  EXPECT_THAT(msg, HasSubstr("16-bit"));
}

TEST(SliceStack, CorruptSliceIsNamed) {
  ScratchDir dir;
  image::WriteImage2D(dir.File("1.png"), MakeSlice(4, 4, 1, 8, 0));
  WriteText(dir.File("2.png"), "this is not a PNG");
  const std::string msg = ErrorOf([&] { ReadVolume(dir.path().string()); });
  EXPECT_THAT(msg, HasSubstr("2.png"));
}

TEST(SliceStack, EmptyDirectoryIsRefused) {
  ScratchDir dir;
  WriteText(dir.File("readme.txt"), "nothing here");
  const std::string msg = ErrorOf([&] { ReadVolume(dir.path().string()); });
  EXPECT_THAT(msg, HasSubstr(dir.path().string()));
  EXPECT_THAT(msg, HasSubstr("no volume"));
  EXPECT_THROW(ReadSliceStack(dir.path().string()), Error);
}

TEST(SliceStack, SpacingOptionApplies) {
  ScratchDir dir;
  image::WriteImage2D(dir.File("1.png"), MakeSlice(4, 4, 1, 8, 0));
  RawOptions opt;
  opt.spacing = std::array<double, 3>{0.3, 0.3, 1.5};
  EXPECT_EQ(ReadVolume(dir.path().string(), opt).spacing[2], 1.5);
  EXPECT_EQ(ReadVolume(dir.path().string()).spacing[2], 1.0);
}

TEST(SliceStack, OrientationOptionPlacesTheStack) {
  ScratchDir dir;
  image::WriteImage2D(dir.File("1.png"), MakeSlice(4, 4, 1, 8, 0));
  image::WriteImage2D(dir.File("2.png"), MakeSlice(4, 4, 1, 8, 1));
  RawOptions opt;
  opt.spacing = std::array<double, 3>{0.3, 0.3, 1.5};
  EXPECT_FALSE(ReadVolume(dir.path().string(), opt).has_orientation);
  opt.orientation = "LPI";
  const Volume v = ReadVolume(dir.path().string(), opt);
  EXPECT_EQ(v.orientation_source, OrientationSource::kFlag);
  EXPECT_EQ(OrientationLetters(v.orientation), "LPI");
  EXPECT_EQ(v.orientation[10], -1.5);
  opt.volume_index = 1;
  EXPECT_THAT(ErrorOf([&] { ReadVolume(dir.path().string(), opt); }), HasSubstr("single volume"));
}

}  // namespace
}  // namespace zc::volume
