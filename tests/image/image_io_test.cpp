#include "common/image/image_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <dlfcn.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <random>

#include "common/image/plugin_api.h"
#include "common/util/check.h"
#include "common/util/file.h"
#include "tests/scratch.h"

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

// A PNG file's chunks in order, by type and content, the pixel stream (IDAT) by type only.
std::vector<std::string> PngChunksOtherThanPixels(const std::string& path) {
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  std::vector<std::string> chunks;
  size_t at = 8;
  while (at + 12 <= bytes.size()) {
    const uint8_t* p = bytes.data() + at;
    const size_t length = (size_t{p[0]} << 24) | (size_t{p[1]} << 16) | (size_t{p[2]} << 8) | p[3];
    if (at + 12 + length > bytes.size()) break;
    const std::string type(p + 4, p + 8);
    chunks.push_back(type == "IDAT" ? type : type + ":" + std::string(p + 8, p + 8 + length));
    at += 12 + length;
  }
  return chunks;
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

// PNG output is written with libpng, not the OpenImageIO module: the file must read back as the
// module's own PNG of the same image did — the same samples and the same metadata — and, for
// ASCII metadata, hold the same chunks apart from the compressed pixel stream (the module puts
// UTF-8 into tEXt, which PNG defines as Latin-1; libpng's file has it as iTXt).
TEST(ImageIo, LibpngPngEqualsTheModulesPng) {
  void* module = ::dlopen(ZC_IMAGE_MODULE_PATH, RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(module, nullptr) << ::dlerror();
  using Entry = const plugin::Api* (*)();
  const auto entry = reinterpret_cast<Entry>(::dlsym(module, "zc_image_plugin"));
  ASSERT_NE(entry, nullptr);
  const plugin::Api& oiio = *entry();
  ASSERT_EQ(oiio.version, plugin::kVersion);
  ScratchDir dir;
  const plugin::Metadata ascii = {{"zerocast:version", "0.1.0"},
                                  {"zerocast:volume", "ch2.zcv"},
                                  {"zerocast:camera", R"({"azimuth":30,"elevation":0})"},
                                  {"zerocast:transfer_function", std::string(300, 'x')},
                                  {"Comment", "multi\nline"}};
  plugin::Metadata utf8 = ascii;
  utf8[1].second = "Kopf-\xc3\xbc.nii.gz";
  for (int channels : {1, 2, 3, 4}) {
    SCOPED_TRACE(channels);
    const FloatImage img = Gradient(37, 23, channels);
    const std::string ours = dir.File(Cat("ours", std::to_string(channels), ".png"));
    const std::string theirs = dir.File(Cat("oiio", std::to_string(channels), ".png"));
    for (const plugin::Metadata* meta : {&ascii, const_cast<const plugin::Metadata*>(&utf8)}) {
      WriteImage(ours, img, *meta);
      ASSERT_EQ(oiio.write_image(theirs, img, *meta), "");
      const Image2D a = ReadImage(ours), b = ReadImage(theirs);
      EXPECT_EQ(a.width, b.width);
      EXPECT_EQ(a.height, b.height);
      EXPECT_EQ(a.channels, b.channels);
      EXPECT_EQ(a.bits, 8);
      EXPECT_TRUE(a.data == b.data);
      EXPECT_EQ(ReadImageMetadata(ours), ReadImageMetadata(theirs));
      if (meta == &ascii) {
        EXPECT_EQ(PngChunksOtherThanPixels(ours), PngChunksOtherThanPixels(theirs));
      }
    }
  }
}

TEST(ImageIo, PngRefusesAKeyPngCannotHold) {
  ScratchDir dir;
  const std::string msg = ErrorOf([&] {
    WriteImage(dir.File("k.png"), Gradient(2, 2, 3), {{std::string(80, 'k'), "v"}});
  });
  EXPECT_THAT(msg, HasSubstr("k.png"));
  EXPECT_THAT(msg, HasSubstr("PNG keyword"));
  EXPECT_FALSE(fs::exists(dir.File("k.png")));
}

}  // namespace
}  // namespace zc::image
