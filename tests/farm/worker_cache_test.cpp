// A worker's volume cache in a real farm: a damaged copy fetched again, the least recently used
// volume evicted.
#include "tests/farm/farm_processes.h"

namespace zc::test {
namespace {

class WorkerCache : public FarmProcesses {};

TEST_F(WorkerCache, CorruptCachedVolumeIsFetchedAgain) {
  StartMaster();
  StartWorker("w");
  WaitForWorkers(1);
  ASSERT_EQ(FarmRender("first.png", "--size 24x24").status, 0);
  workers_.clear();  // stop the worker, then damage its cached copy
  bool damaged = false;
  for (const auto& e : fs::directory_iterator(P("cache_w")))
    if (e.path().extension() == ".zcv") {
      std::fstream f(e.path(), std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(200);
      f.put('\x5a');
      damaged = true;
    }
  ASSERT_TRUE(damaged);
  StartWorker("w");
  WaitForWorkers(1);
  const auto r = FarmRender("second.png", "--size 24x24");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(ReadText(P("worker_w.log")).find("fetching it again"), std::string::npos);
}

TEST_F(WorkerCache, WorkerCacheEvictsTheLeastRecentlyUsedVolume) {
  zc::codec::EncodeOptions o;
  o.target = 0.07;
  zc::codec::WriteZcv(
      zc::codec::Encode(zc::test::Phantom({40, 40, 40}, zc::volume::VoxelType::kU8, 255), o),
      P("vols/second.zcv"));
  const auto limit =
      std::max(fs::file_size(P("vols/phantom.zcv")), fs::file_size(P("vols/second.zcv"))) + 1;
  StartMaster();
  workers_.push_back(std::make_unique<Process>(
      std::vector<std::string>{ZC_WORKER_PATH, "--master", address_, "--cache", P("cache_w"),
                               "--threads", "1", "--name", "w", "--cache-limit",
                               std::to_string(limit)},
      P("worker_w.log")));
  WaitForWorkers(1);
  ASSERT_EQ(FarmRender("a.png", "--size 16x16").status, 0);
  const auto r = RunCmd(std::string(ZC_CLI_PATH) + " render second --master " + address_ + " -o " +
                        P("b.png") + " --size 16x16");
  ASSERT_EQ(r.status, 0) << r.out;
  int cached = 0;
  for (const auto& e : fs::directory_iterator(P("cache_w")))
    cached += e.path().extension() == ".zcv";
  EXPECT_EQ(cached, 1);
  EXPECT_NE(ReadText(P("worker_w.log")).find("evicted"), std::string::npos);
  // The evicted volume still renders: the worker fetches it again.
  EXPECT_EQ(FarmRender("c.png", "--size 16x16").status, 0);
}

}  // namespace
}  // namespace zc::test
