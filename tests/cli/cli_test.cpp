// Runs the real `zerocast` binary as a user would, on files the test writes.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/volume/io.h"
#include "tests/codec/test_volumes.h"

namespace fs = std::filesystem;

namespace {

struct Result {
  int status = -1;
  std::string out;
};

Result RunCli(const std::string& args) {
  const std::string cmd = std::string(ZC_CLI_PATH) + " " + args + " 2>&1";
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return r;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("zc_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(Cli, CompressInspectDecompressRawLossless) {
  const auto v = zc::test::Phantom({33, 20, 18}, zc::volume::VoxelType::kU16, 4000);
  {
    std::ofstream f(P("vol.raw"), std::ios::binary);
    f.write(reinterpret_cast<const char*>(v.data.data()), static_cast<std::streamsize>(v.data.size()));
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
              double(j["uncompressed_bytes"].get<int64_t>()) / j["compressed_bytes"].get<double>(), 1e-9);
  r = RunCli("decompress " + P("vol.zcv") + " -o " + P("back.raw"));
  ASSERT_EQ(r.status, 0) << r.out;
  std::ifstream back(P("back.raw"), std::ios::binary);
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(back)), {});
  EXPECT_TRUE(bytes == v.data);
}

TEST_F(Cli, LossyDefaultTargetReportsError) {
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

TEST_F(Cli, BadInputsExitOneWithAMessage) {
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
  r = RunCli("compress " + P("short.raw") + " --dims 4,4,4 --type u8 --target 150% -o " + P("x.zcv"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--target"), std::string::npos);
  r = RunCli("compress " + P("short.raw") + " --dims 4,0,4 --type u8 -o " + P("x.zcv"));
  EXPECT_EQ(r.status, 1) << r.out;
  r = RunCli("compress " + P("short.raw") + " --dims 2147483648,2147483648,2147483648 --type u16 -o " + P("x.zcv"));
  EXPECT_EQ(r.status, 1) << r.out;
}

TEST_F(Cli, BadUsageExitsTwo) {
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

TEST_F(Cli, RealHeadRoundTrip) {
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
