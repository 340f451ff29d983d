// Redistribute jobs on a real farm: the baseline's frame equals the compressed farm's.
#include "tests/farm/farm_processes.h"

namespace zc::test {
namespace {

class FarmRedistribute : public FarmProcesses {};

// The baseline the paper argues against: the volume's cells split over the workers with a cell
// server, the rest fetched from their owners while rendering. Same pixels as the compressed
// farm (and a local render) of the same file, at 100% and at 7%.
TEST_F(FarmRedistribute, RedistributeFrameEqualsTheCompressedFarmFrame) {
  {
    zc::codec::EncodeOptions o;
    o.target = 1.0;
    const auto v = zc::test::Phantom({60, 52, 44}, zc::volume::VoxelType::kU16, 4000);
    zc::codec::WriteZcv(zc::codec::Encode(v, o), P("vols/full.zcv"));
  }
  StartMaster();
  // Without workers that serve cells, a redistribute job is refused with the reason.
  StartWorker("plain");
  WaitForWorkers(1);
  auto r = FarmRender("x.exr", "--redistribute --size 16x16");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("--peers"), std::string::npos) << r.out;
  StartWorker("a", 1, "", {"--peers", "127.0.0.1:0"});
  StartWorker("b", 1, "", {"--peers", "127.0.0.1:0"});
  WaitForWorkers(3);
  const std::string view = "--size 96x80 --tile 4x4 --azimuth 35 --elevation 20 --shade --alpha";
  for (const char* volume : {"full", "phantom"}) {
    const std::string cli = std::string(ZC_CLI_PATH) + " render " + volume + " --master " +
                            address_ + " " + view + " --json -o ";
    r = RunCmd(cli + P(std::string(volume) + "_farm.exr"));
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_EQ(nlohmann::json::parse(r.out)["partitions"], 0);
    r = RunCmd(cli + P(std::string(volume) + "_redist.exr") + " --redistribute");
    ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master.log"));
    const auto farm = ExrPixels(P(std::string(volume) + "_farm.exr"));
    ASSERT_FALSE(farm.empty());
    EXPECT_TRUE(ExrPixels(P(std::string(volume) + "_redist.exr")) == farm) << volume;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["partitions"], 2) << r.out;  // a and b serve; "plain" only fetches
    EXPECT_GT(j["cells_fetched"].get<uint64_t>(), 0u) << r.out;
    EXPECT_GT(j["fetch_bytes"].get<uint64_t>(), j["cells_fetched"].get<uint64_t>() * 64) << r.out;
    EXPECT_EQ(j["cells_decoded"], 0) << r.out;  // nothing reconstructed while rendering
  }
  const std::string logs = ReadText(P("worker_a.log")) + ReadText(P("worker_b.log"));
  EXPECT_NE(logs.find("serving part 0 of 2"), std::string::npos) << logs;
  EXPECT_NE(logs.find("serving part 1 of 2"), std::string::npos) << logs;
  ASSERT_EQ(LocalRender("local.exr", view).status, 0);
  EXPECT_TRUE(ExrPixels(P("local.exr")) == ExrPixels(P("phantom_redist.exr")));

  // A member that dies takes its part with it: the job fails with a message naming it. b is
  // killed as soon as it has its part of a new volume ready, before the frame can finish.
  {
    zc::codec::EncodeOptions o;
    o.target = 0.5;
    const auto v = zc::test::Phantom({60, 52, 44}, zc::volume::VoxelType::kU16, 4000, 11);
    zc::codec::WriteZcv(zc::codec::Encode(v, o), P("vols/other.zcv"));
  }
  const auto parts_served = [&] {
    const std::string log = ReadText(P("worker_b.log"));
    size_t n = 0;
    for (size_t at = log.find("serving part"); at != std::string::npos;
         at = log.find("serving part", at + 1))
      ++n;
    return n;
  };
  const size_t before = parts_served();
  std::thread killer([&] {
    for (int i = 0; i < 2000 && parts_served() == before; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    workers_[2]->Kill(SIGKILL);  // "b"
  });
  r = RunCmd(std::string(ZC_CLI_PATH) + " render other --master " + address_ + " -o " +
             P("lost.exr") + " --redistribute --size 512x512 --tile 4x4 --step 0.05");
  killer.join();
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("worker b"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(P("lost.exr")));
}

}  // namespace
}  // namespace zc::test
