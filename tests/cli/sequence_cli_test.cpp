// Frame sequences through the real `zerocast` binary: numbered files and animated GIFs.
#include <cstdio>
#include <filesystem>
#include <utility>
#include <vector>

#include "common/volume/io.h"
#include "tests/cli/cli_fixture.h"
#include "tests/support/test_volumes.h"

namespace {

using zc::test::Cli;
using zc::test::FileBytes;
using zc::test::JsonOf;
using zc::test::RunCli;
namespace fs = std::filesystem;

class CliSequence : public Cli {};

// A sequence's frames are the single-frame renders of their cameras, byte for byte (pixels
// and provenance), numbered by the -o pattern; --json gives one object per frame.
TEST_F(CliSequence, OrbitFramesAreTheSingleFrameRendersOfTheirCameras) {
  const auto v = zc::test::Phantom({30, 28, 26}, zc::volume::VoxelType::kU16, 4000);
  zc::volume::WriteVolume(v, P("vol.nrrd"));
  ASSERT_EQ(RunCli("compress " + P("vol.nrrd") + " -o " + P("vol.zcv") + " --quiet").status, 0);
  const std::string view = " --size 40x30 --elevation 15 --shade";
  auto r = RunCli("render " + P("vol.zcv") + " -o " + P("f_%03d.png") + " --orbit 4 --azimuth 30" +
                  view);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("wrote 4 frames"), std::string::npos) << r.out;
  for (int i = 0; i < 4; ++i) {
    const std::string single = P("single_" + std::to_string(i) + ".png");
    ASSERT_EQ(RunCli("render " + P("vol.zcv") + " -o " + single + " --azimuth " +
                     std::to_string(30 + 90 * i) + view)
                  .status,
              0);
    char name[16];
    std::snprintf(name, sizeof name, "f_%03d.png", i);
    EXPECT_EQ(FileBytes(P(name)), FileBytes(single)) << name;
  }
  EXPECT_FALSE(fs::exists(P("f_004.png")));

  r = RunCli("render " + P("vol.zcv") + " -o " + P("r_%d.png") + " --azimuth 0:90:45 --json" +
             view);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = JsonOf(r.out);
  ASSERT_EQ(j["frames"].size(), 3u);
  EXPECT_EQ(j["frames"][2]["image"], P("r_2.png"));
  EXPECT_GT(j["frames"][1]["samples"].get<int64_t>(), 0);
  ASSERT_EQ(
      RunCli("render " + P("vol.zcv") + " -o " + P("at45.png") + " --azimuth 45" + view).status, 0);
  EXPECT_EQ(FileBytes(P("r_1.png")), FileBytes(P("at45.png")));
}

// An animated .gif holds the whole orbit; what a sequence cannot write is refused before
// rendering, with what -o needs.
TEST_F(CliSequence, OrbitToAGifAndSequenceOutputsThatCannotWork) {
  const auto v = zc::test::Phantom({20, 20, 20}, zc::volume::VoxelType::kU8, 200);
  zc::volume::WriteVolume(v, P("vol.nrrd"));
  auto r = RunCli("render " + P("vol.nrrd") + " -o " + P("orbit.gif") + " --orbit 5 --size 32x32");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string gif = FileBytes(P("orbit.gif"));
  ASSERT_GE(gif.size(), 6u);
  EXPECT_EQ(gif.substr(0, 6), "GIF89a");
  const auto info = zc::test::RunCommand("oiiotool --info -v " + P("orbit.gif"));
  ASSERT_EQ(info.status, 0) << info.out;
  EXPECT_NE(info.out.find("5 subimages: 32x32"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("LoopCount: 0"), std::string::npos) << info.out;

  const std::string vol = "render " + P("vol.nrrd") + " --size 8x8 ";
  for (const auto& [flags, says] : std::vector<std::pair<std::string, std::string>>{
           {"-o " + P("one.png") + " --orbit 3", "need a frame number in the file name"},
           {"-o " + P("f_%d_%d.png") + " --orbit 3", "one frame number"},
           {"-o " + P("a.gif") + " --orbit 3 --alpha", "a .gif has no alpha channel"},
           {"-o " + P("a.gif"), "a .gif holds a frame sequence"},
           {"-o " + P("f_%d.png") + " --orbit 3 --azimuth 0:90:45", "give one"},
           {"-o " + P("f_%d.png") + " --azimuth 0:90:0", "STEP must be non-zero"},
           {"-o " + P("a.gif") + " --orbit 3 --fps 0", "--fps"}}) {
    r = RunCli(vol + flags);
    EXPECT_EQ(r.status, 1) << flags << "\n" << r.out;
    EXPECT_NE(r.out.find(says), std::string::npos) << flags << "\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(P("one.png")));
}

}  // namespace
