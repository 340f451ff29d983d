#include "worker/volume_cache.h"

#include <gtest/gtest.h>

#include <chrono>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "common/util/hash.h"
#include "master/volume_library.h"
#include "tests/support/scratch.h"
#include "tests/support/zcv_fixtures.h"

namespace zc::worker {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

// A cache whose requests are answered by the master's own volume library, in memory.
class VolumeCacheTest : public ::testing::Test {
 protected:
  VolumeCacheTest() : library_((served_.path() / "vols").string()) {
    fs::create_directories(served_.path() / "vols");
  }

  std::string Serve(const std::string& name, unsigned seed = 7) {
    const std::string path =
        test::WritePhantomZcv((served_.path() / "vols" / name).string(), {40, 36, 32}, 0.07, seed);
    library_.Scan();
    return Sha256FileHex(path);
  }

  VolumeCache MakeCache(uint64_t limit = uint64_t{1} << 30, uint64_t window = 4096) {
    return VolumeCache(
        cache_.path().string(), limit, window,
        [this](const proto::VolumeRequest& r) { requests_.push_back(r); },
        [this](const std::string& line) { log_ += line + "\n"; },
        [this](const std::string& sha, const std::string& why) {
          failures_.push_back(sha + ": " + why);
        },
        [this](std::chrono::milliseconds delay, std::function<void()> then) {
          delays_.push_back(delay.count());
          scheduled_.push_back(std::move(then));
        });
  }
  // Runs the retries the cache scheduled (their time has come).
  void RunScheduled() {
    auto due = std::move(scheduled_);
    scheduled_.clear();
    for (auto& f : due) f();
  }

  // Answers requests until the cache says a volume is complete (or nothing is asked).
  bool Answer(VolumeCache& cache, const std::function<void(proto::VolumeChunk&)>& damage = {}) {
    while (!requests_.empty()) {
      const proto::VolumeRequest request = requests_.front();
      requests_.pop_front();
      std::vector<proto::VolumeChunk> chunks;
      library_.Serve(request, 1024, [&](const proto::Envelope& e) {
        chunks.push_back(e.volume_chunk());
        return true;
      });
      for (auto& chunk : chunks) {
        if (damage) damage(chunk);
        if (cache.OnChunk(chunk)) return true;
      }
    }
    return false;
  }

  ScratchDir served_, cache_;
  master::VolumeLibrary library_;
  std::deque<proto::VolumeRequest> requests_;
  std::string log_;
  std::vector<std::string> failures_;
  std::vector<long> delays_;
  std::vector<std::function<void()>> scheduled_;
};

TEST_F(VolumeCacheTest, AFetchGoesWindowByWindowAndTheVerifiedFileOpens) {
  const std::string sha = Serve("v.zcv");
  VolumeCache cache = MakeCache();
  cache.Prepare();
  EXPECT_EQ(cache.Load(sha), nullptr);
  cache.Fetch(sha);
  cache.Fetch(sha);  // one fetch at a time per volume
  ASSERT_EQ(requests_.size(), 1u);
  EXPECT_EQ(requests_.front().offset(), 0u);
  EXPECT_EQ(requests_.front().length(), 4096u);
  ASSERT_TRUE(Answer(cache));
  EXPECT_TRUE(cache.Has(sha));
  EXPECT_FALSE(fs::exists(cache.PathOf(sha) + ".part"));
  EXPECT_EQ(cache.Hashes(), std::vector<std::string>{sha});
  const auto volume = cache.Load(sha);
  ASSERT_NE(volume, nullptr);
  EXPECT_EQ(volume->file->Sha256(), sha);
  EXPECT_EQ(cache.Load(sha), volume);  // opened once
}

TEST_F(VolumeCacheTest, APartialFetchResumesWhereItsPartFileEnds) {
  const std::string sha = Serve("v.zcv");
  VolumeCache cache = MakeCache();
  cache.Prepare();
  const std::string bytes = test::ReadFileBytes(library_.volumes()[0].path);
  std::ofstream(cache.PathOf(sha) + ".part", std::ios::binary).write(bytes.data(), 5000);
  cache.Fetch(sha);
  ASSERT_EQ(requests_.size(), 1u);
  EXPECT_EQ(requests_.front().offset(), 5000u);
  ASSERT_TRUE(Answer(cache));
  EXPECT_NE(cache.Load(sha), nullptr);
  EXPECT_NE(log_.find("resuming at 5000 bytes"), std::string::npos) << log_;
}

TEST_F(VolumeCacheTest, AFetchedFileThatDoesNotMatchItsHashIsFetchedAgain) {
  const std::string sha = Serve("v.zcv");
  VolumeCache cache = MakeCache();
  cache.Prepare();
  cache.Fetch(sha);
  int restarts = 0;
  bool damaged = false;
  // One bit flipped on the way: the whole file fails its hash and is asked for again from its
  // first byte, after a backoff; the second time it arrives intact.
  auto damage = [&](proto::VolumeChunk& chunk) {
    if (chunk.offset() == 0) ++restarts;
    if (!damaged && chunk.offset() == 2048) {
      (*chunk.mutable_data())[10] ^= 1;
      damaged = true;
    }
  };
  EXPECT_FALSE(Answer(cache, damage));
  EXPECT_TRUE(requests_.empty());  // waits for its backoff
  ASSERT_EQ(delays_, std::vector<long>{500});
  RunScheduled();
  EXPECT_TRUE(Answer(cache, damage));
  EXPECT_EQ(restarts, 2);
  EXPECT_NE(log_.find("does not match its SHA-256; fetching it again"), std::string::npos) << log_;
  EXPECT_NE(cache.Load(sha), nullptr);
}

// Issue 23, item 7: a master whose file keeps changing (every fetch fails its hash) costs a
// bounded number of fetches, further and further apart, then the volume fails with a message;
// tiles that arrive meanwhile start no new fetch.
TEST_F(VolumeCacheTest, RefetchesBackOffAndGiveUpWithAMessage) {
  const std::string sha = Serve("v.zcv");
  VolumeCache cache = MakeCache();
  cache.Prepare();
  cache.Fetch(sha);
  int fetches = 0;
  for (int round = 0; round < 10 && (!requests_.empty() || !scheduled_.empty()); ++round) {
    ++fetches;
    EXPECT_FALSE(Answer(cache, [](proto::VolumeChunk& chunk) {
      if (chunk.offset() == 0) (*chunk.mutable_data())[100] ^= 1;
    }));
    RunScheduled();
  }
  EXPECT_EQ(fetches, VolumeCache::kMaxFetchAttempts);
  EXPECT_EQ(delays_, (std::vector<long>{500, 1000}));
  ASSERT_EQ(failures_.size(), 1u);
  EXPECT_NE(failures_[0].find("does not match its SHA-256 (3 fetches in a row); giving up"),
            std::string::npos)
      << failures_[0];
  cache.Fetch(sha);  // another tile of the failed job
  EXPECT_TRUE(requests_.empty());
  EXPECT_EQ(failures_.size(), 2u);
}

// A full disk: the write fails, the fetch stops, the volume fails naming the file and the
// error, and its partial file is gone (/dev/full fails every write with ENOSPC).
TEST_F(VolumeCacheTest, AWriteThatFailsFailsTheVolumeInsteadOfFetchingAgain) {
  const std::string sha = Serve("v.zcv");
  VolumeCache cache = MakeCache();
  cache.Prepare();
  fs::create_symlink("/dev/full", cache.PathOf(sha) + ".part");
  cache.Prepare();  // a .part that is not a file is left alone, not a crash
  cache.Fetch(sha);
  EXPECT_FALSE(Answer(cache));
  EXPECT_TRUE(requests_.empty());
  EXPECT_TRUE(scheduled_.empty());
  ASSERT_EQ(failures_.size(), 1u);
  EXPECT_NE(failures_[0].find("cannot write the cache file"), std::string::npos) << failures_[0];
  EXPECT_NE(failures_[0].find("No space left on device"), std::string::npos) << failures_[0];
  EXPECT_FALSE(fs::exists(fs::symlink_status(cache.PathOf(sha) + ".part")));
  EXPECT_FALSE(cache.Has(sha));
}

// Issue 23, item 4: a name from the wire is a SHA-256 or nothing.
TEST_F(VolumeCacheTest, OnlyASha256NamesACachedVolume) {
  VolumeCache cache = MakeCache();
  EXPECT_TRUE(VolumeCache::IsVolumeId(std::string(64, 'a')));
  for (const std::string& bad :
       {std::string("../victim"), std::string(64, 'A'), std::string(63, 'a'), std::string(65, 'a'),
        std::string(62, 'a') + "/.", std::string(), std::string(63, 'a') + '\0'})
    EXPECT_FALSE(VolumeCache::IsVolumeId(bad)) << bad;
  EXPECT_THROW(cache.PathOf("../victim"), Error);
}

TEST_F(VolumeCacheTest, AChunkOutOfStepRestartsTheFetchCleanly) {
  const std::string sha = Serve("v.zcv");
  VolumeCache cache = MakeCache();
  cache.Prepare();
  cache.Fetch(sha);
  requests_.clear();
  proto::VolumeChunk stray;
  stray.set_sha256(sha);
  stray.set_offset(777);
  stray.set_data("x");
  stray.set_total_size(100000);
  EXPECT_FALSE(cache.OnChunk(stray));
  EXPECT_TRUE(requests_.empty());  // after its backoff
  RunScheduled();
  ASSERT_EQ(requests_.size(), 1u);
  EXPECT_EQ(requests_.front().offset(), 0u);
  EXPECT_TRUE(Answer(cache));
}

TEST_F(VolumeCacheTest, ADamagedCachedFileIsRemovedWhenLoaded) {
  const std::string sha = Serve("v.zcv");
  VolumeCache cache = MakeCache();
  cache.Prepare();
  fs::copy_file(library_.volumes()[0].path, cache.PathOf(sha));
  {
    std::fstream f(cache.PathOf(sha), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x5a');
  }
  EXPECT_EQ(cache.Load(sha), nullptr);
  EXPECT_FALSE(cache.Has(sha));
  EXPECT_NE(log_.find("fetching it again"), std::string::npos) << log_;
}

TEST_F(VolumeCacheTest, TheLeastRecentlyUsedVolumeGoesFirstButNeverTheOneJustFetched) {
  const std::string first = Serve("a.zcv", 1), second = Serve("b.zcv", 2),
                    third = Serve("c.zcv", 3);
  const uint64_t size = fs::file_size(library_.volumes()[0].path);
  VolumeCache cache = MakeCache(2 * size + size / 2);  // room for two
  cache.Prepare();
  for (const std::string& sha : {first, second}) {
    cache.Fetch(sha);
    ASSERT_TRUE(Answer(cache));
    ASSERT_NE(cache.Load(sha), nullptr);
  }
  // `first` is used again: `second` is now the least recently used.
  fs::last_write_time(cache.PathOf(second),
                      fs::last_write_time(cache.PathOf(first)) - std::chrono::hours(1));
  cache.Fetch(third);
  ASSERT_TRUE(Answer(cache));
  EXPECT_TRUE(cache.Has(first));
  EXPECT_FALSE(cache.Has(second));
  EXPECT_TRUE(cache.Has(third));
  EXPECT_NE(log_.find("evicted " + second + ".zcv"), std::string::npos) << log_;
  // Even a limit below one volume keeps the one just fetched.
  VolumeCache tiny = MakeCache(1);
  tiny.Fetch(second);
  ASSERT_TRUE(Answer(tiny));
  EXPECT_TRUE(tiny.Has(second));
  EXPECT_FALSE(tiny.Has(first));
  EXPECT_FALSE(tiny.Has(third));
}

TEST_F(VolumeCacheTest, PreparingRemovesWhatACrashLeft) {
  VolumeCache cache = MakeCache();
  cache.Prepare();
  const std::string dead(64, 'd'), half(64, 'a');
  { std::ofstream(cache.PathOf(dead) + ".part"); }
  { std::ofstream(cache.PathOf(half) + ".part") << "some bytes"; }
  cache.Prepare();
  EXPECT_FALSE(fs::exists(cache.PathOf(dead) + ".part"));
  EXPECT_TRUE(fs::exists(cache.PathOf(half) + ".part"));  // resumable
}

}  // namespace
}  // namespace zc::worker
