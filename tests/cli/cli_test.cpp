// Runs the real `zerocast` binary as a user would, on files the test writes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <bit>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sstream>

#include "common/codec/zcv_file.h"
#include "common/image/image_io.h"
#include "common/volume/io.h"
#include "tests/cli/cli_fixture.h"
#include "tests/support/run_command.h"
#include "tests/support/test_volumes.h"

namespace fs = std::filesystem;

namespace {

using zc::test::Cli;
using zc::test::JsonOf;
using zc::test::Result;
using zc::test::RunCli;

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
  const auto j = JsonOf(r.out);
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
  const auto j = JsonOf(r.out);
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
  const auto j = JsonOf(r.out);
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
  const auto j = JsonOf(r.out);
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

// The image module (OpenImageIO) is loaded only for what needs it: a render to PNG maps none
// of its libraries (libpng writes the file), one to EXR or TIFF loads it to write the image,
// and a missing module is then a clear error that names the way to point at it.
TEST_F(CliRender, ImageModuleIsLoadedOnlyForExrOrTiffAndAMissingOneIsAClearError) {
  const auto v = zc::test::Phantom({20, 18, 16}, zc::volume::VoxelType::kU16, 4000);
  zc::volume::WriteVolume(v, P("vol.nrrd"));
  ASSERT_EQ(RunCli("compress " + P("vol.nrrd") + " -o " + P("vol.zcv") + " --quiet").status, 0);
  const std::string missing = "ZC_IMAGE_PLUGIN=" + P("no_such_module.so") + " ";
  auto r = zc::test::RunCommand(missing + "LD_DEBUG=files " + std::string(ZC_CLI_PATH) +
                                " render " + P("vol.zcv") + " -o " + P("x.png") + " --size 16x16");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(fs::exists(P("x.png")));
  EXPECT_EQ(r.out.find("libzc_image_oiio"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("libOpenImageIO"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("libpng"), std::string::npos) << "LD_DEBUG shows no libraries: " << r.out;
  r = zc::test::RunCommand("LD_DEBUG=files " + std::string(ZC_CLI_PATH) + " render " +
                           P("vol.zcv") + " -o " + P("x.tif") + " --size 16x16");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("libzc_image_oiio"), std::string::npos) << r.out;
  for (const char* ext : {".exr", ".tif"}) {
    r = zc::test::RunCommand(missing + std::string(ZC_CLI_PATH) + " render " + P("vol.zcv") +
                             " -o " + P(std::string("y") + ext) + " --size 16x16");
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("cannot load the image module"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("ZC_IMAGE_PLUGIN"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(P(std::string("y") + ext)));
  }
  // An output the writer does not know is refused before anything renders, by its list.
  r = RunCli("render " + P("vol.zcv") + " -o " + P("x.jpg") + " --size 16x16");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--output"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("'.jpg' (use .png, .tif, .tiff, .exr, or .gif for a frame sequence)"),
            std::string::npos)
      << r.out;
  // The executable itself does not link OpenImageIO.
  r = zc::test::RunCommand("ldd " + std::string(ZC_CLI_PATH));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out.find("libOpenImageIO"), std::string::npos) << r.out;
}

// ZEROCAST_MASTER stands in for --master (in the form the master prints, or HOST alone for
// the default port); a bad value is an error naming the variable; with neither it is a usage
// error.
TEST_F(Cli, FarmCommandsTakeTheMasterFromTheEnvironment) {
  const std::string cli = std::string(ZC_CLI_PATH);
  auto r = zc::test::RunCommand("env -u ZEROCAST_MASTER " + cli + " workers");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--master"), std::string::npos) << r.out;
  r = zc::test::RunCommand("ZEROCAST_MASTER=zc://127.0.0.1:1 " + cli + " workers");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("cannot reach the master at zc://127.0.0.1:1"), std::string::npos) << r.out;
  r = zc::test::RunCommand("ZEROCAST_MASTER=http://127.0.0.1:1 " + cli + " jobs");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("ZEROCAST_MASTER: 'http://127.0.0.1:1' is not [zc://]HOST[:PORT]"),
            std::string::npos)
      << r.out;
  r = zc::test::RunCommand("ZEROCAST_MASTER=http://127.0.0.1:1 " + cli +
                           " volumes --master zc://127.0.0.1:1");  // the flag wins
  EXPECT_NE(r.out.find("cannot reach the master at zc://127.0.0.1:1"), std::string::npos) << r.out;
  r = zc::test::RunCommand("ZEROCAST_MASTER=127.0.0.1:1 ZEROCAST_TOKEN_FILE=" + P("no_token") +
                           " " + cli + " workers");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find(P("no_token")), std::string::npos) << r.out;
  r = zc::test::RunCommand(cli + " --version");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out.rfind("zerocast ", 0), 0u) << r.out;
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

// --target is a percentage or a fraction with a decimal point; a bare integer is ambiguous.
// compress --psnr picks and prints a target, the file records the request, inspect shows it;
// --psnr with --target is bad usage.
TEST_F(CliCompress, ChoosesTheTargetByQuality) {
  const auto v = zc::test::Phantom({33, 20, 18}, zc::volume::VoxelType::kU16, 4000);
  {
    std::ofstream f(P("vol.raw"), std::ios::binary);
    f.write(reinterpret_cast<const char*>(v.data.data()),
            static_cast<std::streamsize>(v.data.size()));
  }
  const std::string flags = " --dims 33,20,18 --type u16";
  auto r = RunCli("compress " + P("vol.raw") + flags + " -o " + P("q.zcv") + " --psnr 39");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("chose target "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the smallest that meets --psnr 39"), std::string::npos) << r.out;
  r = RunCli("inspect " + P("q.zcv") + " --json --against " + P("vol.raw") + flags);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = JsonOf(r.out);
  EXPECT_EQ(j["requested_psnr_db"], 39.0);
  EXPECT_GE(j["psnr_db"].get<double>(), 39.0);
  EXPECT_EQ(j["face_ratio"].size(), 3u);
  r = RunCli("inspect " + P("q.zcv"));
  EXPECT_NE(r.out.find("chosen by         --psnr 39"), std::string::npos) << r.out;
  r = RunCli("compress " + P("vol.raw") + flags + " -o " + P("x.zcv") + " --psnr 39 --target 5%");
  EXPECT_EQ(r.status, 2) << r.out;
  r = RunCli("compress " + P("vol.raw") + flags + " -o " + P("x.zcv") + " --max-error -1");
  EXPECT_EQ(r.status, 1) << r.out;
}

// inspect's text is for people: sizes with units, numbers with at most 4 significant digits,
// lines within 120 columns (the file's path aside).
TEST_F(CliCompress, InspectTextUsesHumanUnits) {
  const auto v = zc::test::Phantom({33, 20, 18}, zc::volume::VoxelType::kU16, 4000);
  {
    std::ofstream f(P("vol.raw"), std::ios::binary);
    f.write(reinterpret_cast<const char*>(v.data.data()),
            static_cast<std::streamsize>(v.data.size()));
  }
  const std::string flags = " --dims 33,20,18 --type u16";
  ASSERT_EQ(RunCli("compress " + P("vol.raw") + flags + " -o " + P("h.zcv")).status, 0);
  const auto r = RunCli("inspect " + P("h.zcv") + " --against " + P("vol.raw") + flags);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find(" kB of 23.8 kB uncompressed: ratio "), std::string::npos) << r.out;
  EXPECT_FALSE(std::regex_search(r.out, std::regex(R"(\d\.\d{4,}|\d{5,}\.\d)"))) << r.out;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);)
    if (line.find(P("")) == std::string::npos) EXPECT_LE(line.size(), 120u) << line;
}

// --predictor none writes plain Haar (inspect says so, and its cell faces show steps the
// default's do not); an unknown predictor is a usage error.
TEST_F(CliCompress, PredictorNoneWritesPlainHaar) {
  const auto v = zc::test::Phantom({40, 36, 32}, zc::volume::VoxelType::kU16, 4000);
  zc::volume::WriteVolume(v, P("vol.nrrd"));
  double faces[2] = {};
  for (const std::string predictor : {"lifting", "none"}) {
    const std::string out = P(predictor + ".zcv");
    ASSERT_EQ(
        RunCli("compress " + P("vol.nrrd") + " -o " + out + " --quiet --predictor " + predictor)
            .status,
        0);
    const auto r = RunCli("inspect " + out + " --json --against " + P("vol.nrrd"));
    ASSERT_EQ(r.status, 0) << r.out;
    const auto j = JsonOf(r.out);
    EXPECT_EQ(j["predictor"], predictor);
    faces[predictor == "none"] = j["face_ratio"][0].get<double>();
  }
  EXPECT_GT(faces[1], faces[0]);
  EXPECT_EQ(RunCli("compress " + P("vol.nrrd") + " -o " + P("x.zcv") + " --predictor cubic").status,
            2);
}

TEST_F(CliCompress, TargetWithoutAmbiguity) {
  const auto v = zc::test::Phantom({20, 18, 16}, zc::volume::VoxelType::kU8, 255);
  zc::volume::WriteVolume(v, P("v.nrrd"));
  for (const char* bad : {"1", "5", "0%", "0.0", "150%", "-3%"}) {
    SCOPED_TRACE(bad);
    const auto r = RunCli("compress " + P("v.nrrd") + " -o " + P("x.zcv") + " --target " + bad);
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("--target"), std::string::npos) << r.out;
  }
  const auto r = RunCli("compress " + P("v.nrrd") + " -o " + P("x.zcv") + " --target 5");
  EXPECT_NE(r.out.find("'5%'"), std::string::npos) << r.out;
  for (const auto& [text, fraction] :
       std::vector<std::pair<std::string, double>>{{"7%", 0.07}, {"0.07", 0.07}, {"1.0", 1.0}}) {
    SCOPED_TRACE(text);
    ASSERT_EQ(RunCli("compress " + P("v.nrrd") + " -o " + P("y.zcv") + " --quiet --target " + text)
                  .status,
              0);
    const auto j = JsonOf(RunCli("inspect " + P("y.zcv") + " --json").out);
    EXPECT_DOUBLE_EQ(j["target"].get<double>(), fraction);
  }
}

// --view names a pair of angles; with --azimuth or --elevation it is a usage error (exit 2).
// The image records the view, the world frame and the affine.
TEST_F(CliRender, NamedViewsAndTheirMetadata) {
  zc::volume::Volume v = zc::test::Phantom({20, 18, 16}, zc::volume::VoxelType::kU8, 255);
  zc::volume::SetOrientation(v, zc::volume::AffineFromLetters("LAS", {1, 1, 1}, "test"),
                             zc::volume::OrientationSource::kSform);
  zc::volume::WriteVolume(v, P("las.nii"));
  auto r = RunCli("render " + P("las.nii") + " -o " + P("a.png") + " --size 24x24 --view left");
  ASSERT_EQ(r.status, 0) << r.out;
  std::map<std::string, std::string> meta;
  for (const auto& [k, val] : zc::image::ReadImageMetadata(P("a.png"))) meta[k] = val;
  EXPECT_EQ(meta["zerocast:view"], "left");
  EXPECT_NE(meta["zerocast:world_frame"].find("LAS from sform"), std::string::npos)
      << meta["zerocast:world_frame"];
  EXPECT_EQ(meta["zerocast:affine"], "-1 0 0 -0.5; 0 1 0 0.5; 0 0 1 0.5");
  EXPECT_NE(meta["zerocast:camera"].find("\"azimuth\":90"), std::string::npos);
  // The same angles by number give the same pixels.
  ASSERT_EQ(
      RunCli("render " + P("las.nii") + " -o " + P("b.png") + " --size 24x24 --azimuth 90").status,
      0);
  EXPECT_TRUE(zc::image::ReadImage(P("a.png")).data == zc::image::ReadImage(P("b.png")).data);
  EXPECT_EQ(
      RunCli("render " + P("las.nii") + " -o " + P("c.png") + " --view left --azimuth 3").status,
      2);
  r = RunCli("render " + P("las.nii") + " -o " + P("c.png") + " --view sideways");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("anterior, posterior"), std::string::npos) << r.out;
}

// inspect describes any input as the reader took it, orientation included; a .zcv keeps it.
TEST_F(Cli, InspectReportsOrientationOfInputsAndZcv) {
  zc::volume::Volume v = zc::test::Phantom({20, 18, 16}, zc::volume::VoxelType::kI16, 900);
  zc::volume::SetOrientation(v, zc::volume::AffineFromLetters("LPS", {0.5, 0.5, 2}, "test"),
                             zc::volume::OrientationSource::kSform);
  zc::volume::WriteVolume(v, P("lps.nii.gz"));
  auto r = RunCli("inspect " + P("lps.nii.gz"));
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("LPS, from sform"), std::string::npos) << r.out;
  auto j = JsonOf(RunCli("inspect " + P("lps.nii.gz") + " --json").out);
  EXPECT_EQ(j["orientation"], "LPS");
  EXPECT_EQ(j["orientation_source"], "sform");
  EXPECT_EQ(j["affine"][0][0].get<double>(), -0.5);
  EXPECT_EQ(j["dims"], (nlohmann::json{20, 18, 16}));
  ASSERT_EQ(RunCli("compress " + P("lps.nii.gz") + " -o " + P("lps.zcv") + " --quiet").status, 0);
  j = JsonOf(RunCli("inspect " + P("lps.zcv") + " --json").out);
  EXPECT_EQ(j["orientation"], "LPS");
  EXPECT_EQ(j["affine"][2][2].get<double>(), 2.0);
  // A raw file takes its orientation from --orientation, or has none.
  zc::volume::Volume raw = zc::test::Phantom({8, 6, 4}, zc::volume::VoxelType::kU8, 200);
  zc::volume::WriteVolume(raw, P("r.raw"));
  j = JsonOf(RunCli("inspect " + P("r.raw") + " --json").out);
  EXPECT_EQ(j["orientation_source"], "none");
  j = JsonOf(RunCli("inspect " + P("r.raw") + " --orientation ASR --json").out);
  EXPECT_EQ(j["orientation"], "ASR");
  r = RunCli("inspect " + P("r.raw") + " --orientation RAX");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("--orientation"), std::string::npos) << r.out;
  r = RunCli("inspect " + P("lps.nii.gz") + " --orientation RAS");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("carries its own orientation"), std::string::npos) << r.out;
  { std::ofstream(P("v.foo")) << "x"; }
  r = RunCli("inspect " + P("v.foo"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("unknown volume format '.foo'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(".mha"), std::string::npos) << r.out;
}

// The anterior view of the Colin27 head (NIfTI stored RAS) is the previous builds' azimuth
// 180: the golden image was rendered by the commit before patient space (7086e8d) with
// `zerocast render ch2.nii.gz -o ch2_old_azimuth180_128.png --size 128x128 --azimuth 180`.
TEST_F(CliRender, ColinHeadAnteriorViewIsThePreviousAzimuth180) {
  const std::string head = std::string(ZC_MRICRON_DIR) + "/ch2.nii.gz";
  if (!fs::exists(head)) GTEST_SKIP() << "mricron-data not installed (" << head << " missing)";
  const auto r = RunCli("render " + head + " -o " + P("a.png") + " --size 128x128 --view anterior");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto got = zc::image::ReadImage(P("a.png"));
  const auto want =
      zc::image::ReadImage(std::string(ZC_GOLDEN_DIR) + "/ch2_old_azimuth180_128.png");
  ASSERT_EQ(got.data.size(), want.data.size());
  size_t differ = 0;
  for (size_t i = 0; i < got.data.size(); ++i) differ += got.data[i] != want.data[i];
  EXPECT_EQ(differ, 0u) << "of " << got.data.size() << " samples";
  // The default (azimuth 0) is that view too: the face, not the back of the head.
  ASSERT_EQ(RunCli("render " + head + " -o " + P("b.png") + " --size 128x128").status, 0);
  EXPECT_TRUE(zc::image::ReadImage(P("b.png")).data == got.data);
}

// Issue 23, items 3 and 10, through the real program: a NRRD with spacing 1e300 is refused by
// compress, a .zcv forged (checksums recomputed) with data_min > data_max by inspect, one with
// spacing 1e300 by render, each with exit status 1 and the field named; and forged mutants of
// the header and tables render or exit 1, never die on a signal.
TEST_F(CliExitStatus, ForgedAndExtremeFilesExitOneNamingTheField) {
  {
    std::ofstream f(P("far.nrrd"), std::ios::binary);
    f << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: raw\nspacings: 1e300 1 1"
         "\n\n"
      << std::string(24, '\x07');
  }
  auto r = RunCli("compress " + P("far.nrrd") + " -o " + P("far.zcv"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("spacing 1e+300"), std::string::npos) << r.out;

  const auto v = zc::test::Phantom({20, 18, 17}, zc::volume::VoxelType::kU16, 4000);
  zc::test::WriteBytes(P("vol.raw"), v.data);
  ASSERT_EQ(
      RunCli("compress " + P("vol.raw") + " --dims 20,18,17 --type u16 -o " + P("vol.zcv")).status,
      0);
  const std::vector<uint8_t> good = zc::test::ReadBytes(P("vol.zcv"));
  auto forge = [&](const std::string& name, const std::function<void(std::vector<uint8_t>&)>& f) {
    std::vector<uint8_t> bytes = good;
    f(bytes);
    zc::codec::ResealZcv(bytes);
    zc::test::WriteBytes(P(name), bytes);
    return P(name);
  };
  constexpr size_t kSpacingAt = 40, kDataMinAt = 124;  // tests/codec/zcv_mutant_test.cpp
  const std::string swapped = forge("swapped.zcv", [&](std::vector<uint8_t>& b) {
    std::swap_ranges(b.begin() + kDataMinAt, b.begin() + kDataMinAt + 8,
                     b.begin() + kDataMinAt + 8);
  });
  r = RunCli("inspect " + swapped);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("value range min > max"), std::string::npos) << r.out;
  const std::string far = forge("far.zcv", [&](std::vector<uint8_t>& b) {
    const auto bits = std::bit_cast<uint64_t>(1e300);
    for (int i = 0; i < 8; ++i) b[kSpacingAt + i] = static_cast<uint8_t>(bits >> (8 * i));
  });
  r = RunCli("render " + far + " -o " + P("far.png") + " --size 16x16");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("spacing"), std::string::npos) << r.out;

  const size_t tables_end = good.size() / 3;  // the header, block table and octree lie before
  std::mt19937 rng(23);
  int rendered = 0, refused = 0;
  for (int i = 0; i < 40; ++i) {
    const std::string mutant = forge("mutant.zcv", [&](std::vector<uint8_t>& b) {
      for (int k = 0; k < 3; ++k) b[8 + rng() % (tables_end - 8)] = static_cast<uint8_t>(rng());
    });
    r = RunCli("render " + mutant + " -o " + P("m.png") + " --size 16x16");
    ASSERT_TRUE(r.status == 0 || r.status == 1) << "mutant " << i << ": " << r.out;
    (r.status == 0 ? rendered : refused)++;
  }
  EXPECT_GT(refused, 0);
  std::printf("forged mutants: %d rendered, %d refused\n", rendered, refused);
}

}  // namespace
