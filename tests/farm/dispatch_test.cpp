// The master's dispatcher with real workers: tiles stolen, taken back from a killed worker,
// handed to a worker that joins mid-job.
#include "tests/farm/farm_processes.h"

namespace zc::test {
namespace {

class FarmDispatch : public FarmProcesses {};

// With --steal, workers that run dry take queued tiles from deeper queues and their holders
// drop them: frames stay bit-identical, and over several frames of small tiles with workers
// of unequal speed (1 and 2 threads) the master revokes tiles and workers report drops.
TEST_F(FarmDispatch, StealingQueuedTilesKeepsFramesBitIdentical) {
  StartMaster("", {"--steal"});
  StartWorker("one", 1);
  StartWorker("two", 2);
  WaitForWorkers(2);
  const std::string view = "--size 96x80 --azimuth 35 --elevation 20 --shade --alpha --step 0.1";
  ASSERT_EQ(LocalRender("local.exr", view).status, 0);
  const auto local = ExrPixels(P("local.exr"));
  ASSERT_FALSE(local.empty());
  for (int i = 0; i < 4; ++i) {
    const std::string out = "steal_" + std::to_string(i) + ".exr";
    const auto r = FarmRender(out, view + " --tile 4x4");
    ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master.log"));
    EXPECT_TRUE(ExrPixels(P(out)) == local) << "frame " << i;
  }
  const auto w = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + address_);
  ASSERT_EQ(w.status, 0) << w.out;
  const auto j = nlohmann::json::parse(w.out);
  uint64_t revoked = 0, dropped = 0;
  for (const auto& x : j.at("workers")) {
    revoked += x.at("tiles_revoked").get<uint64_t>();
    dropped += x.at("tiles_dropped").get<uint64_t>();
  }
  EXPECT_GT(revoked, 0u) << w.out;
  EXPECT_LE(dropped, revoked) << w.out;
}

TEST_F(FarmDispatch, KilledWorkerMidFrameStillGivesTheSameFrame) {
  StartMaster();
  StartWorker("steady");
  StartWorker("doomed");
  WaitForWorkers(2);
  const std::string view = "--size 256x256 --tile 4x4 --azimuth 10 --step 0.1 --alpha";
  ASSERT_EQ(LocalRender("local.exr", view).status, 0);
  std::thread killer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(400));
    workers_[1]->Kill(SIGKILL);
  });
  const auto r = FarmRender("farm.exr", view);
  killer.join();
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(ExrPixels(P("farm.exr")) == ExrPixels(P("local.exr")));
  // The kill really happened mid-frame: the master took tiles back from the lost worker.
  EXPECT_NE(ReadText(P("master.log")).find("worker doomed left"), std::string::npos)
      << ReadText(P("master.log"));
}

TEST_F(FarmDispatch, WorkerJoiningMidJobTakesTiles) {
  StartMaster();
  StartWorker("early");
  WaitForWorkers(1);
  // A job of small, slow tiles; the late worker starts once the master lists the job. The early
  // worker is held (SIGSTOP) from before the job is submitted until the late one has rendered a
  // tile: a renderer fast enough to finish the frame before a joining worker could take a tile
  // made this test fail now and then (a fixed delay once, a race with the worker's start-up
  // later, and with the job's listing once the AVX-512 packets had made the frame faster).
  const std::string view = "--size 256x256 --tile 4x4 --step 0.02 --json";
  Process* early = workers_.front().get();
  early->Signal(SIGSTOP);
  std::thread late([&] {
    for (int i = 0; i < 200; ++i) {
      const auto jobs = RunCmd(std::string(ZC_CLI_PATH) + " jobs --json --master " + address_);
      if (jobs.out.find("\"id\":") != std::string::npos) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    StartWorker("late");
    for (int i = 0; i < 500; ++i) {  // ≤ 10 s; the early worker resumes in any case
      const auto r = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + address_);
      const auto j = nlohmann::json::parse(r.out, nullptr, false);
      bool took = false;
      if (j.is_object() && j.contains("workers"))
        for (const auto& w : j["workers"])
          took = took || (w.contains("name") && w["name"] == "late" && w.contains("tiles_done") &&
                          w["tiles_done"].get<int64_t>() > 0);
      if (took) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    early->Signal(SIGCONT);
  });
  const auto r = FarmRender("farm.png", view);
  late.join();
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("\"late\""), std::string::npos)
      << "the late worker rendered nothing: " << r.out;
}

}  // namespace
}  // namespace zc::test
