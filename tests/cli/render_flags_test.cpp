#include "client/render_flags.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "common/farm/job_spec.h"
#include "common/render/transfer_function.h"
#include "common/util/check.h"
#include "tests/support/scratch.h"

namespace zc::client {
namespace {

// The flags as `zerocast render ARGS` parses them.
RenderFlags Parse(const std::vector<std::string>& args) {
  RenderFlags flags;
  CLI::App app;
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  CLI::App* render = app.add_subcommand("render");
  flags.Add(render);
  std::vector<std::string> argv = {"render"};
  argv.insert(argv.end(), args.begin(), args.end());
  std::reverse(argv.begin(), argv.end());  // CLI11 takes them last first
  app.parse(argv);
  return flags;
}

TEST(RenderFlags, EveryFlagLandsInItsJobField) {
  const proto::JobSubmit job =
      Parse({"head",       "-o",          "x.exr",   "--size", "320x200", "--azimuth",
             "30",         "--elevation", "-20",     "--zoom", "1.5",     "--perspective",
             "40",         "--step",      "0.25",    "--ert",  "0.9",     "--background",
             "0.5,0.25,1", "--alpha",     "--shade", "--tile", "8x4",     "--tf",
             "mri"})
          .ToJob();
  EXPECT_EQ(job.volume(), "head");
  EXPECT_EQ(job.width(), 320u);
  EXPECT_EQ(job.height(), 200u);
  EXPECT_EQ(job.azimuth(), 30);
  EXPECT_EQ(job.elevation(), -20);
  EXPECT_EQ(job.zoom(), 1.5);
  EXPECT_EQ(job.perspective_fov(), 40);
  EXPECT_EQ(job.step(), 0.25);
  EXPECT_EQ(job.ert(), 0.9);
  EXPECT_EQ(job.background_r(), 0.5f);
  EXPECT_EQ(job.background_g(), 0.25f);
  EXPECT_EQ(job.background_b(), 1.0f);
  EXPECT_TRUE(job.alpha());
  EXPECT_EQ(job.shade(), proto::SHADE_ON);
  EXPECT_EQ(job.tile_width(), 8u);
  EXPECT_EQ(job.tile_height(), 4u);
  EXPECT_EQ(job.transfer_function_json(), std::string(farm::kPresetPrefix) + "mri");
  EXPECT_EQ(job.pixel_format(), proto::PIXEL_FORMAT_FLOAT32);  // EXR keeps floats
  EXPECT_FALSE(job.redistribute());
  // docs/design.md §8's defaults.
  const proto::JobSubmit plain = Parse({"head", "-o", "x.png"}).ToJob();
  EXPECT_EQ(plain.width(), 512u);
  EXPECT_EQ(plain.height(), 512u);
  EXPECT_EQ(plain.zoom(), 1);
  EXPECT_EQ(plain.step(), 0.5);
  EXPECT_EQ(plain.ert(), 0.99);
  EXPECT_EQ(plain.tile_width(), 16u);
  EXPECT_EQ(plain.shade(), proto::SHADE_DEFAULT);
  EXPECT_EQ(plain.transfer_function_json(), std::string(farm::kPresetPrefix) + "auto");
  EXPECT_EQ(plain.pixel_format(), proto::PIXEL_FORMAT_UINT8);  // a PNG stores bytes
  EXPECT_EQ(Parse({"head", "-o", "x.png", "--no-shade"}).ToJob().shade(), proto::SHADE_OFF);
}

TEST(RenderFlags, ATransferFunctionFileTravelsAsItsJson) {
  test::ScratchDir dir;
  { std::ofstream(dir.File("tf.json")) << R"({"points": [[0, 1, 0, 0, 0], [90, 1, 1, 1, 0.5]]})"; }
  const proto::JobSubmit job = Parse({"head", "-o", "x.png", "--tf", dir.File("tf.json")}).ToJob();
  EXPECT_EQ(job.transfer_function_json(),
            render::TransferFunction::Load(dir.File("tf.json")).ToJson());
  EXPECT_THROW(Parse({"head", "-o", "x.png", "--tf", dir.File("missing.json")}).ToJob(), Error);
}

TEST(RenderFlags, AFarmJobMeetsTheFarmsLimitsALocalOneOnlyTheRenderers) {
  EXPECT_NO_THROW(Parse({"v", "-o", "x.png", "--size", "20000x10"}).ToJob());
  EXPECT_THROW(Parse({"v", "-o", "x.png", "--size", "20000x10", "--master", "h:1"}).ToJob(), Error);
  EXPECT_THROW(Parse({"v", "-o", "x.png", "--size", "70000x10"}).ToJob(), Error);
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"--step", "0"},
                                              {"--ert", "1.5"},
                                              {"--elevation", "91"},
                                              {"--background", "2,0,0"},
                                              {"--size", "0x5"},
                                              {"--zoom", "0"}}) {
    std::vector<std::string> args = {"v", "-o", "x.png"};
    args.insert(args.end(), bad.begin(), bad.end());
    EXPECT_THROW(Parse(args).ToJob(), Error) << bad[0];
  }
}

TEST(RenderFlags, ContradictionsAndFlagsTheOtherRenderCannotHonourAreRefused) {
  const auto refusal = [](const std::vector<std::string>& args) {
    return test::ErrorOf([&] { Parse(args).CheckCombination(); });
  };
  EXPECT_NE(refusal({"v", "-o", "x.png", "--shade", "--no-shade"}).find("contradict"),
            std::string::npos);
  EXPECT_NE(refusal({"v", "-o", "x.bmp8"}).find("--output"), std::string::npos);
  EXPECT_NE(refusal({"v", "-o", "x.png", "--redistribute"}).find("--master"), std::string::npos);
  for (const std::vector<std::string>& local :
       {std::vector<std::string>{"--threads", "2"}, {"--no-skip"}, {"--dims", "4,4,4"}}) {
    std::vector<std::string> args = {"v", "-o", "x.png", "--master", "h:1"};
    args.insert(args.end(), local.begin(), local.end());
    EXPECT_NE(refusal(args).find("local"), std::string::npos) << local[0];
  }
  EXPECT_NO_THROW(Parse({"v", "-o", "x.png", "--threads", "2", "--no-skip"}).CheckCombination());
}

}  // namespace
}  // namespace zc::client
