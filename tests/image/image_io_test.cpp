#include "common/image/image_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <random>

#include "common/util/check.h"
#include "tests/support/scratch.h"

namespace zc::image {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using zc::test::Cat;
using zc::test::ErrorOf;
using zc::test::ScratchDir;

FloatImage Gradient(int w, int h, int channels) {
  FloatImage img;
  img.width = w;
  img.height = h;
  img.channels = channels;
  img.pixels.resize(static_cast<size_t>(w * h * channels));
  for (size_t i = 0; i < img.pixels.size(); ++i)
    img.pixels[i] = static_cast<float>(i % 300) / 280.0f - 0.03f;  // spills below 0 and above 1
  return img;
}

TEST(ImageIo, ToByteRoundsAndClamps) {
  EXPECT_EQ(ToByte(0.0f), 0);
  EXPECT_EQ(ToByte(1.0f), 255);
  EXPECT_EQ(ToByte(-3.0f), 0);
  EXPECT_EQ(ToByte(7.0f), 255);
  EXPECT_EQ(ToByte(0.5f), 128);
  for (int k = 0; k < 256; ++k) EXPECT_EQ(ToByte(static_cast<float>(k) / 255.0f), k);
  EXPECT_EQ(ToByte(std::nanf("")), 0);
  EXPECT_EQ(ToByte(std::numeric_limits<float>::infinity()), 255);
  EXPECT_EQ(ToByte(-std::numeric_limits<float>::infinity()), 0);
}

TEST(ImageIo, PngAndTiffStoreToByteOfEveryPixel) {
  ScratchDir dir;
  for (const char* ext : {".png", ".tif", ".tiff"}) {
    for (int channels : {1, 3, 4}) {
      SCOPED_TRACE(std::string(ext) + " " + std::to_string(channels));
      const FloatImage img = Gradient(17, 9, channels);
      const std::string path = dir.File(Cat("g", std::to_string(channels), ext));
      WriteImage(path, img);
      const Image2D back = ReadImage(path);
      EXPECT_EQ(back.width, 17);
      EXPECT_EQ(back.height, 9);
      EXPECT_EQ(back.channels, channels);
      EXPECT_EQ(back.bits, 8);
      ASSERT_EQ(back.data.size(), img.pixels.size());
      for (size_t i = 0; i < img.pixels.size(); ++i)
        ASSERT_EQ(back.data[i], ToByte(img.pixels[i])) << "sample " << i;
    }
  }
}

TEST(ImageIo, NaNPixelsWriteAsZero) {
  ScratchDir dir;
  FloatImage img = Gradient(2, 2, 1);
  img.pixels[1] = std::numeric_limits<float>::quiet_NaN();
  WriteImage(dir.File("n.png"), img);
  EXPECT_EQ(ReadImage(dir.File("n.png")).data[1], 0);
}

TEST(ImageIo, ExrKeepsFloatsAndIsRefusedAsIntegerSlice) {
  ScratchDir dir;
  const FloatImage img = Gradient(8, 4, 4);
  WriteImage(dir.File("f.exr"), img, {{"zerocast:azimuth", "30"}});
  EXPECT_TRUE(fs::exists(dir.File("f.exr")));
  const std::string msg = ErrorOf([&] { ReadImage(dir.File("f.exr")); });
  EXPECT_THAT(msg, HasSubstr("f.exr"));
  EXPECT_THAT(msg, HasSubstr("sample format"));
}

TEST(ImageIo, MetadataRoundTripsInPngTiffAndExr) {
  ScratchDir dir;
  const std::vector<std::pair<std::string, std::string>> meta = {
      {"zerocast:volume", "ch2.nii.gz"},
      {"zerocast:azimuth", "30"},
      {"zerocast:tf", R"({"points": [[0, 0, 0, 0, 0]]})"},
      {"Comment", "multi\nline"}};
  for (const char* ext : {".png", ".tif", ".exr"}) {
    SCOPED_TRACE(ext);
    const std::string path = dir.File(std::string("m") + ext);
    WriteImage(path, Gradient(4, 4, 3), meta);
    std::map<std::string, std::string> got;
    for (const auto& [k, v] : ReadImageMetadata(path)) got[k] = v;
    for (const auto& [k, v] : meta) {
      ASSERT_TRUE(got.count(k)) << k;
      EXPECT_EQ(got[k], v) << k;
    }
  }
}

TEST(ImageIo, WriteImage2DIsLosslessForSixteenBits) {
  ScratchDir dir;
  for (const char* ext : {".png", ".tif"}) {
    for (int channels : {1, 2, 3, 4}) {
      SCOPED_TRACE(std::string(ext) + " " + std::to_string(channels));
      Image2D img;
      img.width = 5;
      img.height = 3;
      img.channels = channels;
      img.bits = 16;
      img.data.resize(static_cast<size_t>(5 * 3 * channels * 2));
      for (size_t i = 0; i < img.data.size() / 2; ++i) {
        const auto v = static_cast<uint16_t>(i * 4111 + 3);
        std::memcpy(&img.data[2 * i], &v, 2);
      }
      const std::string path = dir.File(Cat("w", std::to_string(channels), ext));
      WriteImage2D(path, img);
      const Image2D back = ReadImage(path);
      EXPECT_EQ(back.bits, 16);
      EXPECT_EQ(back.channels, channels);
      EXPECT_TRUE(back.data == img.data);
    }
  }
}

TEST(ImageIo, ErrorsNameTheFile) {
  ScratchDir dir;
  const FloatImage img = Gradient(4, 4, 3);
  std::string msg = ErrorOf([&] { WriteImage(dir.File("a.bmp"), img); });
  EXPECT_THAT(msg, HasSubstr("a.bmp"));
  EXPECT_THAT(msg, HasSubstr("extension"));

  msg = ErrorOf([&] { WriteImage(dir.File("missing/dir/a.png"), img); });
  EXPECT_THAT(msg, HasSubstr("missing/dir"));

  FloatImage wrong = img;
  wrong.pixels.pop_back();
  msg = ErrorOf([&] { WriteImage(dir.File("w.png"), wrong); });
  EXPECT_THAT(msg, HasSubstr("w.png"));

  msg = ErrorOf([&] { ReadImage(dir.File("nope.png")); });
  EXPECT_THAT(msg, HasSubstr("nope.png"));

  std::FILE* f = std::fopen(dir.File("junk.png").c_str(), "wb");
  std::fputs("not a png at all", f);
  std::fclose(f);
  msg = ErrorOf([&] { ReadImage(dir.File("junk.png")); });
  EXPECT_THAT(msg, HasSubstr("junk.png"));

  Image2D bad;
  bad.width = 2;
  bad.height = 2;
  bad.channels = 1;
  bad.bits = 12;
  msg = ErrorOf([&] { WriteImage2D(dir.File("b.png"), bad); });
  EXPECT_THAT(msg, HasSubstr("b.png"));
  EXPECT_THAT(ErrorOf([&] { WriteImage2D(dir.File("b.exr"), bad); }), HasSubstr("b.exr"));

  // Nothing half-written is left behind.
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_THAT(entry.path().filename().string(), ::testing::Not(HasSubstr(".tmp-")));
}

}  // namespace
}  // namespace zc::image
