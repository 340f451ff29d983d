// A job's life at the master: what a farm job may carry, cancellation, ended jobs forgotten by
// the workers.
#include "tests/farm/farm_processes.h"

namespace zc::test {
namespace {

class FarmJobs : public FarmProcesses {};

TEST_F(FarmJobs, LocalOnlyFlagsAreRefusedWithAFarm) {
  for (const char* flag : {"--threads 2", "--no-skip", "--dims 4,4,4"}) {
    const auto r = RunCmd(std::string(ZC_CLI_PATH) + " render phantom --master 127.0.0.1:1 -o " +
                          P("x.png") + " " + flag);
    EXPECT_EQ(r.status, 1) << flag;
    EXPECT_NE(r.out.find("local"), std::string::npos) << flag << ": " << r.out;
  }
}

TEST_F(FarmJobs, CancelStopsAJobAndFreesTheWorkers) {
  StartMaster();
  StartWorker("w");
  WaitForWorkers(1);
  Result slow;
  std::thread t([&] { slow = FarmRender("slow.png", "--size 512x512 --tile 64x64 --step 0.01"); });
  std::string id;
  for (int i = 0; i < 100 && id.empty(); ++i) {
    const auto jobs = RunCmd(std::string(ZC_CLI_PATH) + " jobs --json --master " + address_);
    const auto at = jobs.out.find("\"id\":");
    if (at != std::string::npos)
      id = std::to_string(std::stoll(jobs.out.substr(at + 5)));
    else
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_FALSE(id.empty());
  const auto c = RunCmd(std::string(ZC_CLI_PATH) + " cancel " + id + " --master " + address_);
  EXPECT_EQ(c.status, 0) << c.out;
  t.join();
  EXPECT_EQ(slow.status, 1);
  EXPECT_NE(slow.out.find("cancelled"), std::string::npos) << slow.out;
  // The master revoked the job's tiles and the worker dropped the ones it had queued (it
  // holds 8 on its one thread): its next heartbeat (every 2 s) reports them.
  uint64_t revoked = 0, dropped = 0;
  for (int i = 0; i < 100 && dropped == 0; ++i) {
    const auto w = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + address_);
    ASSERT_EQ(w.status, 0) << w.out;
    const auto j = nlohmann::json::parse(w.out);
    ASSERT_EQ(j.at("workers").size(), 1u) << w.out;
    revoked = j["workers"][0].at("tiles_revoked").get<uint64_t>();
    dropped = j["workers"][0].at("tiles_dropped").get<uint64_t>();
    if (dropped == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_GE(revoked, 1u);
  EXPECT_GE(dropped, 1u);
  EXPECT_LE(dropped, revoked);
  // The worker is free again: a new job renders.
  EXPECT_EQ(FarmRender("next.png", "--size 24x24").status, 0);
}

// A worker forgets the jobs that ended (protocol 6): the master names them in the worker's
// next batch, so after five frames it keeps the last one's scene, not all five (a daemon
// rendering an animation kept every frame's scene and tables before).
TEST_F(FarmJobs, WorkersForgetEndedJobs) {
  StartMaster();
  StartWorker("w");
  WaitForWorkers(1);
  for (int i = 0; i < 5; ++i)
    ASSERT_EQ(FarmRender("f" + std::to_string(i) + ".png",
                         "--size 32x32 --azimuth " + std::to_string(10 * i))
                  .status,
              0);
  // Its heartbeat (every 2 s) reports what it keeps: wait for one sent after the last frame.
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  const auto w = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + address_);
  ASSERT_EQ(w.status, 0) << w.out;
  EXPECT_EQ(nlohmann::json::parse(w.out)["workers"][0].at("jobs_held").get<uint32_t>(), 1u)
      << w.out;
  EXPECT_EQ(FarmRender("f5.png", "--size 32x32").status, 0);  // and it still renders
}

}  // namespace
}  // namespace zc::test
