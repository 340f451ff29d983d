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

// The id of the first job `zerocast jobs --json` lists, once there is one ("" after 5 s).
std::string FirstJobId(const std::string& address) {
  for (int i = 0; i < 100; ++i) {
    const auto r = RunCmd(std::string(ZC_CLI_PATH) + " jobs --json --master " + address);
    if (r.status == 0) {
      const auto j = nlohmann::json::parse(r.out);
      if (!j.at("jobs").empty()) return std::to_string(j["jobs"][0].at("id").get<uint64_t>());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return "";
}

// A job can be followed from submit to its end and after: queued while no worker is there,
// then cancelled when its client gives up; a finished one is done with its workers and times;
// a cancelled one says who cancelled it. `jobs` shows the active ones, `--all` the history,
// newest first, `job ID` one of them.
TEST_F(FarmJobs, TheHistoryShowsEveryJobWithHowItEnded) {
  StartMaster();
  Result waited;
  std::thread waiting([&] { waited = FarmRender("q.png", "--size 32x32 --timeout 3"); });
  const std::string queued = FirstJobId(address_);
  ASSERT_FALSE(queued.empty());
  auto one = RunCmd(std::string(ZC_CLI_PATH) + " job " + queued + " --json --master " + address_);
  ASSERT_EQ(one.status, 0) << one.out;
  auto j = nlohmann::json::parse(one.out).at("job");
  EXPECT_EQ(j.at("state"), "queued");
  EXPECT_TRUE(j.at("started_at").is_null());
  EXPECT_NE(j.at("client").get<std::string>().find('@'), std::string::npos) << j;  // user@host
  waiting.join();
  EXPECT_EQ(waited.status, 1) << waited.out;

  StartWorker("w");
  WaitForWorkers(1);
  ASSERT_EQ(FarmRender("done.png", "--size 48x32 --tile 16x16").status, 0);
  Result slow;
  std::thread t([&] { slow = FarmRender("slow.png", "--size 512x512 --tile 64x64 --step 0.01"); });
  const std::string cancelled = FirstJobId(address_);
  ASSERT_FALSE(cancelled.empty());
  ASSERT_EQ(
      RunCmd(std::string(ZC_CLI_PATH) + " cancel " + cancelled + " --master " + address_).status,
      0);
  t.join();
  EXPECT_EQ(slow.status, 1);

  const auto all = RunCmd(std::string(ZC_CLI_PATH) + " jobs --all --json --master " + address_);
  ASSERT_EQ(all.status, 0) << all.out;
  const auto jobs = nlohmann::json::parse(all.out).at("jobs");
  ASSERT_EQ(jobs.size(), 3u) << all.out;
  EXPECT_EQ(std::to_string(jobs[0].at("id").get<uint64_t>()), cancelled);  // newest first
  EXPECT_EQ(jobs[0].at("state"), "cancelled");
  EXPECT_EQ(jobs[0].at("message").get<std::string>().rfind("cancelled by ", 0), 0u) << jobs[0];
  EXPECT_EQ(jobs[1].at("state"), "done");
  EXPECT_EQ(jobs[1].at("tiles_done"), jobs[1].at("tiles_total"));
  EXPECT_EQ(jobs[1].at("width"), 48);
  ASSERT_EQ(jobs[1].at("workers").size(), 1u);
  EXPECT_EQ(jobs[1]["workers"][0].at("name"), "w");
  EXPECT_FALSE(jobs[1].at("ended_at").is_null());
  EXPECT_GT(jobs[1].at("seconds").get<double>(), 0.0);
  EXPECT_EQ(std::to_string(jobs[2].at("id").get<uint64_t>()), queued);
  EXPECT_EQ(jobs[2].at("state"), "cancelled");  // its client timed out and left
  EXPECT_NE(jobs[2].at("message").get<std::string>().find("left"), std::string::npos) << jobs[2];

  // Nothing active: `jobs` says so; its text tables show each job's state on one line.
  auto text = RunCmd(std::string(ZC_CLI_PATH) + " jobs --master " + address_);
  EXPECT_EQ(text.out, "no queued or running jobs (--all shows ended ones)\n");
  text = RunCmd(std::string(ZC_CLI_PATH) + " jobs --all --master " + address_);
  ASSERT_EQ(text.status, 0) << text.out;
  EXPECT_EQ(std::count(text.out.begin(), text.out.end(), '\n'), 4) << text.out;
  EXPECT_NE(text.out.find(" done "), std::string::npos) << text.out;
  text = RunCmd(std::string(ZC_CLI_PATH) + " job " + std::to_string(jobs[1].at("id").get<int>()) +
                " --master " + address_);
  EXPECT_NE(text.out.find(": done\n"), std::string::npos) << text.out;
  const int rendered =
      jobs[1].at("tiles_total").get<int>() - jobs[1].at("background_tiles").get<int>();
  EXPECT_NE(text.out.find("w (" + std::to_string(rendered) + " tiles)"), std::string::npos)
      << text.out;
  const auto missing = RunCmd(std::string(ZC_CLI_PATH) + " job 999 --master " + address_);
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.out.find("no job 999"), std::string::npos) << missing.out;
}

}  // namespace
}  // namespace zc::test
