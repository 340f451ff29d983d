// The redistribution baseline's parts: partition arithmetic, the cell wire form, and cell
// servers on real loopback sockets feeding the renderer — the frame must equal the frame
// rendered from the compressed volume itself.
#include <gtest/gtest.h>

#include <cstring>

#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/redist/cell_peer.h"
#include "common/redist/partitioned_source.h"
#include "common/render/frame_renderer.h"
#include "common/render/ray_caster.h"
#include "common/util/check.h"
#include "tests/support/test_volumes.h"

namespace zc::redist {
namespace {

TEST(Partition, PartsCoverEveryBlockOnceInEqualRuns) {
  for (int64_t blocks : {1, 7, 64, 90 * 32 * 32 + 5})
    for (uint32_t count : {1u, 2u, 3u, 8u, 13u}) {
      int64_t smallest = blocks, largest = 0;
      for (uint32_t i = 0; i < count; ++i) {
        const int64_t b = PartBegin(blocks, i, count), e = PartBegin(blocks, i + 1, count);
        smallest = std::min(smallest, e - b);
        largest = std::max(largest, e - b);
        for (int64_t k = b; k < e; ++k) ASSERT_EQ(OwnerOf(k, blocks, count), i);
      }
      EXPECT_EQ(PartBegin(blocks, 0, count), 0);
      EXPECT_EQ(PartBegin(blocks, count, count), blocks);
      EXPECT_LE(largest - smallest, 1) << blocks << " blocks in " << count;
    }
}

TEST(Partition, CellsTravelNarrowWhenTheyFitAndExactlyEitherWay) {
  std::vector<float> narrow(64), wide(64);
  for (int i = 0; i < 64; ++i) {
    narrow[i] = static_cast<float>(i * 1000);
    wide[i] = static_cast<float>(i * 1000 - 70000);  // negative and > 65535 values
  }
  std::string data;
  PackCell(narrow.data(), 64, data);
  EXPECT_EQ(data.size(), 1u + 64 * 2);
  PackCell(wide.data(), 64, data);
  EXPECT_EQ(data.size(), 1u + 64 * 2 + 1 + 64 * 4);
  std::vector<float> a(64), b(64);
  size_t at = 0;
  UnpackCell(data, at, a.data(), 64);
  UnpackCell(data, at, b.data(), 64);
  EXPECT_EQ(at, data.size());
  EXPECT_EQ(a, narrow);
  EXPECT_EQ(b, wide);
  at = 0;
  EXPECT_THROW(UnpackCell(std::string_view(data).substr(0, 100), at, a.data(), 64), Error);
  std::string bad(129, '\0');
  bad[0] = 3;
  at = 0;
  EXPECT_THROW(UnpackCell(bad, at, a.data(), 64), Error);
}

std::unique_ptr<codec::ZcvFile> Compressed(double target) {
  const auto v = test::Phantom({45, 38, 50}, volume::VoxelType::kU16, 4000.0);
  codec::EncodeOptions o;
  o.target = target;
  return codec::ZcvFile::FromBytes(codec::SerializeZcv(codec::Encode(v, o)), "phantom.zcv");
}

render::RenderRequest Request() {
  render::RenderRequest r;
  r.width = 61;
  r.height = 47;
  r.camera.azimuth_deg = 30;
  r.camera.elevation_deg = 20;
  r.tf = render::TransferFunction(
      {{0, 0, 0, 0, 0}, {800, 1, 0.8, 0.6, 0.0}, {2000, 1, 0.9, 0.8, 0.3}, {4000, 1, 1, 1, 0.9}},
      {});
  return r;
}

render::Frame Render(const render::VolumeSource& source, int threads) {
  const render::Scene scene(source, Request());
  render::FrameOptions o;
  o.tile_width = o.tile_height = 8;
  o.threads = threads;
  return render::RenderFrame(scene, o);
}

TEST(PartitionedSource, FrameFromPeersEqualsTheCompressedFrame) {
  for (double target : {1.0, 0.07}) {
    const auto file = Compressed(target);
    const codec::CompressedVolume& volume = file->volume();
    const render::CompressedSource compressed(volume);
    const render::Frame expected = Render(compressed, 2);

    constexpr uint32_t kParts = 3;
    const std::string sha = "phantom";
    std::vector<std::unique_ptr<CellServer>> servers;
    std::vector<net::HostPort> peers;
    std::vector<std::shared_ptr<const OwnedCells>> owned;
    for (uint32_t i = 0; i < kParts; ++i) {
      servers.push_back(std::make_unique<CellServer>(net::HostPort{"127.0.0.1", 0}, "secret"));
      owned.push_back(std::make_shared<OwnedCells>(volume, Part{i, kParts}, 1));
      servers.back()->Publish(sha, owned.back());
      peers.push_back(servers.back()->address());
    }
    // A member (owns part 1) and a worker that owns nothing and fetches every cell.
    for (uint32_t index : {1u, kParts}) {
      const PartitionedSource source(volume, {sha, {index, kParts}, peers, {}, "secret", "w"},
                                     index < kParts ? owned[index] : nullptr);
      const render::Frame got = Render(source, 2);
      ASSERT_EQ(got.pixels.size(), expected.pixels.size());
      EXPECT_EQ(0, std::memcmp(got.pixels.data(), expected.pixels.data(),
                               got.pixels.size() * sizeof(float)))
          << "target " << target << ", part " << index;
      EXPECT_EQ(got.counters.samples, expected.counters.samples);
      EXPECT_EQ(got.counters.cells_decoded, 0u);  // nothing decoded while rendering
    }
    uint64_t served = 0;
    for (auto& s : servers) served += s->cells_served();
    EXPECT_GT(served, 0u);
  }
}

TEST(PartitionedSource, FetchCountersCountRemoteCellsOnly) {
  const auto file = Compressed(1.0);
  const codec::CompressedVolume& volume = file->volume();
  CellServer server({"127.0.0.1", 0}, "");
  auto part0 = std::make_shared<OwnedCells>(volume, Part{0, 2}, 1);
  auto part1 = std::make_shared<OwnedCells>(volume, Part{1, 2}, 1);
  server.Publish("v", part1);
  const PartitionedSource source(
      volume, {"v", {0, 2}, {{"127.0.0.1", 1}, server.address()}, {}, "", "w"}, part0);
  auto thread = source.OpenThread(1 << 20);
  auto* t = dynamic_cast<PartitionedThread*>(thread.get());
  ASSERT_NE(t, nullptr);
  std::vector<float> expect(64);
  const int64_t own = part0->begin(), remote = part1->begin();
  volume.DecodeCellValues(own, 5, expect.data());
  EXPECT_EQ(0, std::memcmp(t->Cell(own, 5), expect.data(), 256));
  EXPECT_EQ(t->TakeFetchCounters().cells, 0u);
  volume.DecodeCellValues(remote, 9, expect.data());
  EXPECT_EQ(0, std::memcmp(t->Cell(remote, 9), expect.data(), 256));
  EXPECT_EQ(0, std::memcmp(t->Cell(remote, 9), expect.data(), 256));  // cached
  const FetchCounters c = t->TakeFetchCounters();
  EXPECT_EQ(c.cells, 1u);
  EXPECT_GT(c.bytes, 64u * 2);
  EXPECT_EQ(t->cell_hits(), 1u);
}

TEST(CellPeer, WrongTokenAndUnservedPartsAreRefusedWithReasons) {
  const auto file = Compressed(1.0);
  CellServer server({"127.0.0.1", 0}, "right");
  server.set_publish_wait(std::chrono::milliseconds(50));
  try {
    CellClient client(server.address(), "wrong", "w");
    FAIL() << "a wrong token was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("wrong token"), std::string::npos) << e.what();
  }
  CellClient client(server.address(), "right", "w");
  const uint64_t key = 0;
  std::vector<float> out(64);
  try {
    client.Fetch("v", {0, 2}, {&key, 1}, 64, out.data());
    FAIL() << "a part nobody published was served";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not serve part 0 of 2"), std::string::npos)
        << e.what();
  }
  // A server that refuses a request closes the connection: the next request fails clearly.
  EXPECT_THROW(client.Fetch("v", {0, 2}, {&key, 1}, 64, out.data()), Error);
  // Without a token a cell server stays on loopback.
  EXPECT_THROW(CellServer({"0.0.0.0", 0}, ""), Error);
}

TEST(CellPeer, StopEndsConnectionsAndLaterFetchesFailClearly) {
  const auto file = Compressed(1.0);
  auto owned = std::make_shared<OwnedCells>(file->volume(), Part{0, 1}, 1);
  auto server = std::make_unique<CellServer>(net::HostPort{"127.0.0.1", 0}, "");
  server->Publish("v", owned);
  CellClient client(server->address(), "", "w");
  const uint64_t key = 3;
  std::vector<float> out(64);
  EXPECT_GT(client.Fetch("v", {0, 1}, {&key, 1}, 64, out.data()), 0u);
  server->Stop();
  try {
    client.Fetch("v", {0, 1}, {&key, 1}, 64, out.data());
    FAIL() << "a stopped server answered";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("peer at 127.0.0.1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace zc::redist
