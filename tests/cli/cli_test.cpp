// Runs the real `zerocast` binary as a user would, on files the test writes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/image/image_io.h"
#include "common/volume/io.h"
#include "tests/support/run_command.h"
#include "tests/support/test_volumes.h"

namespace fs = std::filesystem;

namespace {

using Result = zc::test::CommandResult;

Result RunCli(const std::string& args) {
  return zc::test::RunCommand(std::string(ZC_CLI_PATH) + " " + args);
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("zc_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// Suites by what they exercise: compress / inspect / decompress, exit statuses, render.
class CliCompress : public Cli {};
class CliExitStatus : public Cli {};
class CliRender : public Cli {};

TEST_F(CliCompress, CompressInspectDecompressRawLossless) {
  const auto v = zc::test::Phantom({33, 20, 18}, zc::volume::VoxelType::kU16, 4000);
  {
    std::ofstream f(P("vol.raw"), std::ios::binary);
    f.write(reinterpret_cast<const char*>(v.data.data()),
            static_cast<std::streamsize>(v.data.size()));
  }
  const std::string flags = " --dims 33,20,18 --type u16";
  auto r = RunCli("compress " + P("vol.raw") + flags + " -o " + P("vol.zcv") + " --target 100%");
  ASSERT_EQ(r.status, 0) << r.out;
  r = RunCli("inspect " + P("vol.zcv") + " --json --against " + P("vol.raw") + flags);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dims"], nlohmann::json({33, 20, 18}));
  EXPECT_EQ(j["voxel_type"], "u16");
  EXPECT_EQ(j["uncompressed_bytes"], 33 * 20 * 18 * 2);
  EXPECT_DOUBLE_EQ(j["target"].get<double>(), 1.0);
  EXPECT_EQ(j["max_abs_error"], 0.0);
  EXPECT_EQ(j["rmse"], 0.0);
  EXPECT_TRUE(j["psnr_db"].is_null());
  EXPECT_GT(j["peak"].get<double>(), 3000);
  EXPECT_NEAR(j["ratio"].get<double>(),
              double(j["uncompressed_bytes"].get<int64_t>()) / j["compressed_bytes"].get<double>(),
              1e-9);
  r = RunCli("decompress " + P("vol.zcv") + " -o " + P("back.raw"));
  ASSERT_EQ(r.status, 0) << r.out;
  std::ifstream back(P("back.raw"), std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(back)), {});
  EXPECT_TRUE(bytes == v.data);
}

TEST_F(CliCompress, LossyDefaultTargetReportsError) {
  const auto v = zc::test::Phantom({40, 40, 40}, zc::volume::VoxelType::kU8, 255);
  zc::volume::WriteVolume(v, P("vol.nii.gz"));
  auto r = RunCli("compress " + P("vol.nii.gz") + " -o " + P("vol.zcv"));
  ASSERT_EQ(r.status, 0) << r.out;
  r = RunCli("inspect " + P("vol.zcv") + " --json --against " + P("vol.nii.gz"));
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_DOUBLE_EQ(j["target"].get<double>(), 0.07);
  EXPECT_GT(j["rmse"].get<double>(), 0.0);
  EXPECT_GT(j["psnr_db"].get<double>(), 20.0);
  EXPECT_GT(j["ratio"].get<double>(), 1.0);
}

TEST_F(CliExitStatus, BadInputsExitOneWithAMessage) {
  auto r = RunCli("inspect " + P("missing.zcv"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("missing.zcv"), std::string::npos) << r.out;
  { std::ofstream(P("junk.zcv")) << "not a volume at all, sorry"; }
  r = RunCli("inspect " + P("junk.zcv"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("not a .zcv file"), std::string::npos) << r.out;
  { std::ofstream(P("short.raw")) << "12345"; }
  r = RunCli("compress " + P("short.raw") + " --dims 4,4,4 --type u8 -o " + P("x.zcv"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_FALSE(fs::exists(P("x.zcv")));
  r = RunCli("compress " + P("short.raw") + " --dims 4,4,4 --type u8 --target 150% -o " +
             P("x.zcv"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--target"), std::string::npos);
  r = RunCli("compress " + P("short.raw") + " --dims 4,0,4 --type u8 -o " + P("x.zcv"));
  EXPECT_EQ(r.status, 1) << r.out;
  r = RunCli("compress " + P("short.raw") +
             " --dims 2147483648,2147483648,2147483648 --type u16 -o " + P("x.zcv"));
  EXPECT_EQ(r.status, 1) << r.out;
}

TEST_F(CliExitStatus, BadUsageExitsTwo) {
  EXPECT_EQ(RunCli("").status, 2);
  EXPECT_EQ(RunCli("compress").status, 2);
  EXPECT_EQ(RunCli("frobnicate").status, 2);
  EXPECT_EQ(RunCli("inspect a.zcv --no-such-flag").status, 2);
  for (const char* sub : {"compress", "inspect", "decompress"}) {
    const auto r = RunCli(std::string(sub) + " --help");
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub;
  }
}

TEST_F(CliCompress, RealHeadRoundTrip) {
  const std::string head = std::string(ZC_MRICRON_DIR) + "/ch2.nii.gz";
  if (!fs::exists(head)) GTEST_SKIP() << "mricron-data not installed (" << head << " absent)";
  auto r = RunCli("compress " + head + " -o " + P("head.zcv") + " --target 100%");
  ASSERT_EQ(r.status, 0) << r.out;
  r = RunCli("inspect " + P("head.zcv") + " --json --against " + head);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dims"], nlohmann::json({181, 217, 181}));
  EXPECT_EQ(j["max_abs_error"], 0.0);
}

}  // namespace

namespace {

TEST_F(CliRender, RenderWritesImageJsonAndProvenance) {
  const auto v = zc::test::Phantom({30, 28, 26}, zc::volume::VoxelType::kU16, 4000);
  zc::volume::WriteVolume(v, P("vol.nrrd"));
  ASSERT_EQ(RunCli("compress " + P("vol.nrrd") + " -o " + P("vol.zcv") + " --quiet").status, 0);
  auto r = RunCli("render " + P("vol.zcv") + " -o " + P("img.png") +
                  " --size 40x30 --azimuth 30 --elevation 15 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"seconds", "samples", "samples_skipped", "cells_decoded", "image"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_GT(j["samples"].get<int64_t>(), 0);
  EXPECT_GT(j["cells_decoded"].get<int64_t>(), 0);
  EXPECT_EQ(j["image"], P("img.png"));
  const auto img = zc::image::ReadImage(P("img.png"));
  EXPECT_EQ(img.width, 40);
  EXPECT_EQ(img.height, 30);
  bool has_sha = false, has_camera = false;
  for (const auto& [k, val] : zc::image::ReadImageMetadata(P("img.png"))) {
    if (k == "zerocast:volume_sha256") has_sha = val.size() == 64;
    if (k == "zerocast:camera") has_camera = val.find("\"azimuth\":30") != std::string::npos;
  }
  EXPECT_TRUE(has_sha);
  EXPECT_TRUE(has_camera);
  // The uncompressed input renders too, and a lossless .zcv renders the same pixels.
  ASSERT_EQ(
      RunCli("compress " + P("vol.nrrd") + " -o " + P("lossless.zcv") + " --target 100% --quiet")
          .status,
      0);
  ASSERT_EQ(
      RunCli("render " + P("vol.nrrd") + " -o " + P("a.png") + " --size 40x30 --alpha").status, 0);
  ASSERT_EQ(
      RunCli("render " + P("lossless.zcv") + " -o " + P("b.png") + " --size 40x30 --alpha").status,
      0);
  EXPECT_TRUE(zc::image::ReadImage(P("a.png")).data == zc::image::ReadImage(P("b.png")).data);
}

// The image module (OpenImageIO) is loaded only to write the image: a render maps none of
// its libraries, and a missing module is a clear error that names the way to point at it.
TEST_F(CliRender, ImageModuleIsLoadedOnlyToWriteAndAMissingOneIsAClearError) {
  const auto v = zc::test::Phantom({20, 18, 16}, zc::volume::VoxelType::kU16, 4000);
  zc::volume::WriteVolume(v, P("vol.nrrd"));
  ASSERT_EQ(RunCli("compress " + P("vol.nrrd") + " -o " + P("vol.zcv") + " --quiet").status, 0);
  auto r = zc::test::RunCommand("ZC_IMAGE_PLUGIN=" + P("no_such_module.so") + " " +
                                std::string(ZC_CLI_PATH) + " render " + P("vol.zcv") + " -o " +
                                P("x.png") + " --size 16x16");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("cannot load the image module"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ZC_IMAGE_PLUGIN"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(P("x.png")));
  // An output the writer does not know is refused before anything renders, by its list.
  r = RunCli("render " + P("vol.zcv") + " -o " + P("x.jpg") + " --size 16x16");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--output"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("'.jpg' (use .png, .tif, .tiff or .exr)"), std::string::npos) << r.out;
  // The executable itself does not link OpenImageIO.
  r = zc::test::RunCommand("ldd " + std::string(ZC_CLI_PATH));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out.find("libOpenImageIO"), std::string::npos) << r.out;
}

TEST_F(CliRender, RenderRefusesBadArguments) {
  const auto v = zc::test::Phantom({12, 12, 12}, zc::volume::VoxelType::kU8, 255);
  zc::volume::WriteVolume(v, P("vol.nii"));
  ASSERT_EQ(RunCli("compress " + P("vol.nii") + " -o " + P("vol.zcv") + " --quiet").status, 0);
  { std::ofstream(P("bad_tf.json")) << R"({"points": [[0, 0, 0, 0, 0], [255, 1, 1, 1, 2.0]]})"; }
  const std::string base = "render " + P("vol.zcv") + " -o " + P("x.png") + " --size 8x8 ";
  for (const std::string& flags : std::vector<std::string>{
           "--elevation 91", "--elevation -90.5", "--size 0x5", "--step 0", "--step -1", "--zoom 0",
           "--ert 0", "--ert 1.5", "--background 2,0,0", "--tf nosuchpreset",
           "--tf " + P("bad_tf.json"), "--tf " + P("missing.json")}) {
    const auto r = RunCli(base + flags);
    EXPECT_EQ(r.status, 1) << flags << ": " << r.out;
    EXPECT_NE(r.out.find("error:"), std::string::npos) << flags;
  }
  // A truncated .zcv is refused by name.
  std::ifstream in(P("vol.zcv"), std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
  std::ofstream(P("cut.zcv"), std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  const auto r = RunCli("render " + P("cut.zcv") + " -o " + P("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("truncated"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(P("x.png")));
}

TEST_F(CliRender, RenderExtremes) {
  const auto one = zc::test::MakeVolume({1, 1, 1}, zc::volume::VoxelType::kU8,
                                        [](int64_t, int64_t, int64_t, int) { return 9.0; });
  zc::volume::WriteVolume(one, P("one.nii"));
  EXPECT_EQ(RunCli("render " + P("one.nii") + " -o " + P("one.png") + " --size 1x1").status, 0);
  const auto v = zc::test::Phantom({16, 16, 16}, zc::volume::VoxelType::kU8, 255);
  zc::volume::WriteVolume(v, P("v.nii"));
  EXPECT_EQ(
      RunCli("render " + P("v.nii") + " -o " + P("big.exr") + " --size 4096x4096 --step 64").status,
      0);
  EXPECT_EQ(RunCli("render " + P("v.nii") + " -o " + P("down.tif") + " --elevation 90 --size 32x32")
                .status,
            0);
  EXPECT_EQ(RunCli("render " + P("v.nii") + " -o " + P("in.png") +
                   " --perspective 60 --zoom 10 --size 32x32 --shade")
                .status,
            0);
  EXPECT_EQ(
      RunCli("render " + P("v.nii") + " -o " + P("tiny.png") + " --step 0.001 --size 8x8").status,
      0);
}

}  // namespace
