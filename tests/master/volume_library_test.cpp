#include "master/volume_library.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/util/hash.h"
#include "tests/support/scratch.h"
#include "tests/support/zcv_fixtures.h"

namespace zc::master {
namespace {

using test::ScratchDir;

TEST(VolumeLibrary, FindsAVolumeByFileNameStemOrHashAndNothingElse) {
  ScratchDir dir;
  const std::string path = test::WritePhantomZcv(dir.File("head.zcv"));
  { std::ofstream(dir.File("notes.txt")) << "not a volume"; }
  { std::ofstream(dir.File("broken.zcv")) << "not a zcv at all"; }  // skipped, said on stderr
  VolumeLibrary library(dir.path().string());
  library.Scan();
  ASSERT_EQ(library.volumes().size(), 1u);
  const std::string sha = Sha256FileHex(path);
  for (const std::string& key : std::vector<std::string>{"head.zcv", "head", sha}) {
    const VolumeEntry* v = library.Find(key);
    ASSERT_NE(v, nullptr) << key;
    EXPECT_EQ(v->sha256, sha);
    EXPECT_EQ(v->frame.dims(), (std::array<int64_t, 3>{40, 36, 32}));
  }
  for (const std::string& key :
       std::vector<std::string>{"notes.txt", "broken", "../head.zcv", path, ""})
    EXPECT_EQ(library.Find(key), nullptr) << key;
  EXPECT_EQ(library.Names(), "head.zcv");
}

TEST(VolumeLibrary, AVolumeAddedLaterIsFoundWithoutARestart) {
  ScratchDir dir;
  VolumeLibrary library(dir.path().string());
  library.Scan();
  EXPECT_EQ(library.Names(), "no volumes");
  test::WritePhantomZcv(dir.File("late.zcv"));
  EXPECT_NE(library.Find("late"), nullptr);  // not known: scanned again
}

TEST(VolumeLibrary, ServesTheBytesAskedForInChunksOfTheGivenSize) {
  ScratchDir dir;
  const std::string path = test::WritePhantomZcv(dir.File("v.zcv"));
  const std::string bytes = test::ReadFileBytes(path);
  VolumeLibrary library(dir.path().string());
  library.Scan();
  proto::VolumeRequest request;
  request.set_sha256(Sha256FileHex(path));
  for (const auto& [offset, length] :
       std::vector<std::pair<uint64_t, uint64_t>>{{0, 0}, {100, 5000}, {bytes.size() - 10, 1000}}) {
    request.set_offset(offset);
    request.set_length(length);
    std::string got;
    uint64_t next = offset;
    const auto served = library.Serve(request, 1024, [&](const proto::Envelope& e) {
      EXPECT_TRUE(e.has_volume_chunk());
      EXPECT_EQ(e.volume_chunk().offset(), next);
      EXPECT_LE(e.volume_chunk().data().size(), 1024u);
      EXPECT_EQ(e.volume_chunk().total_size(), bytes.size());
      next += e.volume_chunk().data().size();
      got += e.volume_chunk().data();
      return true;
    });
    const size_t end = length == 0 ? bytes.size() : std::min<size_t>(bytes.size(), offset + length);
    EXPECT_EQ(got, bytes.substr(offset, end - offset)) << offset;
    EXPECT_EQ(served.bytes, end - offset);
    EXPECT_FALSE(served.sink_full);
  }
}

TEST(VolumeLibrary, ARequestItCannotServeGetsOneErrorAndAFullSinkStopsIt) {
  ScratchDir dir;
  const std::string path = test::WritePhantomZcv(dir.File("v.zcv"));
  VolumeLibrary library(dir.path().string());
  library.Scan();
  std::vector<proto::Envelope> sent;
  const auto keep = [&](const proto::Envelope& e) {
    sent.push_back(e);
    return true;
  };
  proto::VolumeRequest request;
  request.set_sha256("v");  // a stem is no hash: workers ask by hash only
  EXPECT_EQ(library.Serve(request, 1024, keep).bytes, 0u);
  request.set_sha256(Sha256FileHex(path));
  request.set_offset(1u << 30);
  library.Serve(request, 1024, keep);
  ASSERT_EQ(sent.size(), 2u);
  EXPECT_EQ(sent[0].error().code(), proto::ERROR_NOT_FOUND);
  EXPECT_EQ(sent[1].error().code(), proto::ERROR_NOT_FOUND);

  request.set_offset(0);
  int taken = 0;
  const auto served = library.Serve(request, 1024, [&](const proto::Envelope&) {
    return ++taken <= 3;  // the fourth chunk does not fit
  });
  EXPECT_TRUE(served.sink_full);
  EXPECT_EQ(served.bytes, 3u * 1024);
  EXPECT_EQ(taken, 4);
}

// Issue 23, item 7: a served file edited in place after it was hashed (same path and inode, new
// contents) is noticed at the next request for it: hashed again, its old SHA-256 refused with
// a message, the new one served.
TEST(VolumeLibrary, AFileChangedSinceItWasHashedIsHashedAgainNotServedUnderItsOldHash) {
  ScratchDir dir;
  const std::string path = test::WritePhantomZcv(dir.File("v.zcv"));
  const std::string other = test::WritePhantomZcv(dir.File("other.tmp"), {40, 36, 32}, 0.07, 99);
  VolumeLibrary library(dir.path().string());
  library.Scan();
  const std::string old_sha = Sha256FileHex(path);
  const auto inode = StampOf(path)->inode;
  {
    std::ifstream in(other, std::ios::binary);
    std::ofstream out(path, std::ios::binary | std::ios::in | std::ios::out);  // in place
    out << in.rdbuf();
  }
  std::filesystem::resize_file(path, std::filesystem::file_size(other));
  ASSERT_EQ(StampOf(path)->inode, inode);
  const std::string new_sha = Sha256FileHex(path);
  ASSERT_NE(new_sha, old_sha);
  std::vector<proto::Envelope> sent;
  const auto keep = [&](const proto::Envelope& e) {
    sent.push_back(e);
    return true;
  };
  proto::VolumeRequest request;
  request.set_sha256(old_sha);
  const auto served = library.Serve(request, 1 << 20, keep);
  EXPECT_TRUE(served.changed);
  EXPECT_EQ(served.bytes, 0u);
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_NE(sent[0].error().message().find("changed on the master's disk"), std::string::npos)
      << sent[0].error().message();
  ASSERT_NE(library.Find("v"), nullptr);
  EXPECT_EQ(library.Find("v")->sha256, new_sha);
  EXPECT_FALSE(library.Changed(new_sha));
  sent.clear();
  EXPECT_FALSE(library.Serve(request, 1 << 20, keep).changed);  // simply unknown now
  ASSERT_EQ(sent.size(), 1u);
  EXPECT_NE(sent[0].error().message().find("no volume with SHA-256"), std::string::npos);
  request.set_sha256(new_sha);
  sent.clear();
  EXPECT_EQ(library.Serve(request, 1 << 20, keep).bytes, StampOf(path)->size);
}

}  // namespace
}  // namespace zc::master
