// A worker's volume cache in a real farm: a damaged copy fetched again, the least recently used
// volume evicted.
#include "common/util/hash.h"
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

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// Issue 23, item 7: a cache disk that is full (the .part file is /dev/full: every write fails
// with ENOSPC) used to be an endless refetch loop. Now the job fails with the reason, after one
// fetch, and the worker stays up.
TEST_F(WorkerCache, AFullCacheDiskFailsTheJobWithTheReasonInsteadOfRefetching) {
  const std::string sha = Sha256FileHex(P("vols/phantom.zcv"));
  fs::create_directories(P("cache_w"));
  fs::create_symlink("/dev/full", P("cache_w/" + sha + ".zcv.part"));
  StartMaster();
  StartWorker("w");
  WaitForWorkers(1);
  const auto r = FarmRender("x.png", "--size 24x24 --timeout 60");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("cannot write the cache file"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("No space left on device"), std::string::npos) << r.out;
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const std::string log = ReadText(P("worker_w.log"));
  EXPECT_EQ(Count(log, "fetching volume"), 1u) << log;
  EXPECT_EQ(::kill(workers_.back()->pid(), 0), 0) << log;
}

// Issue 23, item 7: a served .zcv edited in place after the master hashed it (same inode, new
// contents) is hashed again when a job names it: the frame is the new file's, not a mix and
// not an endless refetch of a hash that no longer matches.
TEST_F(WorkerCache, AServedVolumeEditedInPlaceIsHashedAgain) {
  StartMaster();
  StartWorker("w");
  WaitForWorkers(1);
  ASSERT_EQ(FarmRender("before.exr", "--size 32x32").status, 0);
  {
    zc::codec::EncodeOptions o;
    o.target = 0.07;
    const auto v = zc::test::Phantom({60, 52, 44}, zc::volume::VoxelType::kU16, 4000, 11);
    zc::codec::WriteZcv(zc::codec::Encode(v, o), P("edited.zcv"));
    std::ifstream in(P("edited.zcv"), std::ios::binary);
    std::ofstream out(P("vols/phantom.zcv"), std::ios::binary | std::ios::in | std::ios::out);
    out << in.rdbuf();
  }
  fs::resize_file(P("vols/phantom.zcv"), fs::file_size(P("edited.zcv")));
  const auto r = FarmRender("after.exr", "--size 32x32 --timeout 60");
  ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master.log"));
  ASSERT_EQ(LocalRender("local.exr", "--size 32x32").status, 0);
  const auto after = ExrPixels(P("after.exr"));
  ASSERT_FALSE(after.empty());
  EXPECT_TRUE(after == ExrPixels(P("local.exr")));
  EXPECT_FALSE(after == ExrPixels(P("before.exr")));
  EXPECT_NE(ReadText(P("master.log")).find("hashing it again"), std::string::npos);
  EXPECT_EQ(Count(ReadText(P("worker_w.log")), "fetching volume"), 2u);
}

// Issue 23, item 5: the worker renders from a private, verified copy of its cache file. The
// file overwritten in the middle, then truncated, under the running worker: the next frames are
// still exactly the first (no wrong pixels, no SIGBUS). Restarted, the worker finds the damage
// at load and fetches the file again.
TEST_F(WorkerCache, ACacheFileDamagedOrTruncatedUnderARunningWorkerChangesNoFrame) {
  // Large enough that its decoded cells overflow a render thread's 16 MiB cache: each frame
  // decodes cells from the file's bytes again.
  fs::remove(P("vols/phantom.zcv"));
  {
    zc::codec::EncodeOptions o;
    o.target = 0.07;
    const auto v = zc::test::Phantom({200, 180, 160}, zc::volume::VoxelType::kU16, 4000);
    zc::codec::WriteZcv(zc::codec::Encode(v, o), P("vols/phantom.zcv"));
  }
  StartMaster();
  StartWorker("w");
  WaitForWorkers(1);
  const std::string view = "--size 64x64 --tile 16x16 --step 0.5 --timeout 60";
  ASSERT_EQ(FarmRender("first.exr", view).status, 0);
  const auto first = ExrPixels(P("first.exr"));
  ASSERT_FALSE(first.empty());
  const std::string sha = Sha256FileHex(P("vols/phantom.zcv"));
  const std::string cached = P("cache_w/" + sha + ".zcv");
  ASSERT_TRUE(fs::exists(cached));
  const auto size = fs::file_size(cached);
  {
    std::fstream f(cached, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 4));
    const std::string junk(size / 2, '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  auto r = FarmRender("damaged.exr", view);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(ExrPixels(P("damaged.exr")) == first);
  fs::resize_file(cached, size / 3);
  r = FarmRender("truncated.exr", view);
  ASSERT_EQ(r.status, 0) << r.out << ReadText(P("worker_w.log"));
  EXPECT_TRUE(ExrPixels(P("truncated.exr")) == first);
  EXPECT_EQ(::kill(workers_.back()->pid(), 0), 0);
  workers_.clear();
  StartWorker("w");
  WaitForWorkers(1);
  r = FarmRender("restarted.exr", view);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(ExrPixels(P("restarted.exr")) == first);
  EXPECT_NE(ReadText(P("worker_w.log")).find("does not match its SHA-256; fetching it again"),
            std::string::npos)
      << ReadText(P("worker_w.log"));
}

}  // namespace
}  // namespace zc::test
