// The redistribution baseline's parts: partition arithmetic, the cell wire form, and cell
// servers on real loopback sockets feeding the renderer — the frame must equal the frame
// rendered from the compressed volume itself.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <functional>
#include <thread>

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

// A raw TCP connection to a cell server: what a silent or hostile peer holds.
int ConnectRaw(const net::HostPort& server) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(server.port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  timeval tv{5, 0};  // bounds the test's own reads
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  return fd;
}

// Reads until the server closes the connection; false if it stays open for 5 s.
bool ClosedByServer(int fd) {
  char buffer[4096];
  while (true) {
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n == 0 || (n < 0 && errno == ECONNRESET)) return true;
    if (n < 0) return false;  // timed out: still open
  }
}

bool WaitFor(const std::function<bool()>& done, std::chrono::milliseconds limit) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return done();
}

// Issue 23, item 2: a peer that connects and says nothing (or stops after authenticating) holds
// its connection only until the server's deadline, and the server keeps serving meanwhile.
TEST(CellPeer, SilentConnectionsAreClosedAtTheirDeadline) {
  const auto file = Compressed(1.0);
  CellServerLimits limits;
  limits.handshake_timeout = std::chrono::milliseconds(300);
  limits.idle_timeout = std::chrono::milliseconds(600);
  CellServer server({"127.0.0.1", 0}, "right", limits);
  server.Publish("v", std::make_shared<OwnedCells>(file->volume(), Part{0, 1}, 1));
  const int silent = ConnectRaw(server.address());
  ASSERT_GE(silent, 0);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(ClosedByServer(silent));  // the challenge arrives, then the close
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(4));
  ::close(silent);

  CellClient idle(server.address(), "right", "w");
  const uint64_t key = 3;
  std::vector<float> out(64);
  EXPECT_GT(idle.Fetch("v", {0, 1}, {&key, 1}, 64, out.data()), 0u);
  EXPECT_TRUE(WaitFor([&] { return server.connections() == 0; }, std::chrono::seconds(4)));
  // The idle connection was closed by the server: the next fetch on it says so, in the way
  // a renderer takes for "connect again".
  EXPECT_THROW(idle.Fetch("v", {0, 1}, {&key, 1}, 64, out.data()), CellConnectionClosed);
  CellClient fresh(server.address(), "right", "w");
  EXPECT_GT(fresh.Fetch("v", {0, 1}, {&key, 1}, 64, out.data()), 0u);
}

// At most max_connections are served at once; the rest wait in the backlog for a slot, and are
// served when one frees (here, when the silent ones time out).
TEST(CellPeer, ConnectionsBeyondTheLimitWaitForASlot) {
  const auto file = Compressed(1.0);
  CellServerLimits limits;
  limits.max_connections = 2;
  limits.handshake_timeout = std::chrono::milliseconds(500);
  CellServer server({"127.0.0.1", 0}, "", limits);
  server.Publish("v", std::make_shared<OwnedCells>(file->volume(), Part{0, 1}, 1));
  std::vector<int> silent;
  for (int i = 0; i < 4; ++i) silent.push_back(ConnectRaw(server.address()));
  EXPECT_TRUE(WaitFor([&] { return server.connections() == 2; }, std::chrono::seconds(2)));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_LE(server.connections(), 2u);
  CellClient client(server.address(), "", "w");  // waits behind the silent ones
  const uint64_t key = 5;
  std::vector<float> out(64);
  EXPECT_GT(client.Fetch("v", {0, 1}, {&key, 1}, 64, out.data()), 0u);
  for (const int fd : silent) {
    EXPECT_TRUE(ClosedByServer(fd));
    ::close(fd);
  }
}

}  // namespace
}  // namespace zc::redist
