// The farm with real processes on loopback (ephemeral ports): zerocast-master, workers and the
// zerocast client, exactly as a user runs them. No mocks.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <OpenImageIO/imageio.h>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "common/image/image_io.h"
#include "tests/codec/test_volumes.h"
#include "tests/run_command.h"

extern char** environ;
namespace fs = std::filesystem;

namespace {

// A child process with its stdout+stderr in a log file.
class Process {
 public:
  Process(std::vector<std::string> args, const std::string& log) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    if (posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Process() {
    Signal(SIGCONT);  // a stopped process would not see the SIGTERM
    Kill(SIGTERM);
  }
  // Sends `sig` and returns (SIGSTOP, SIGCONT).
  void Signal(int sig) {
    if (pid_ > 0) ::kill(pid_, sig);
  }
  void Kill(int sig) {
    if (pid_ <= 0) return;
    ::kill(pid_, sig);
    int st;
    for (int i = 0; i < 100 && ::waitpid(pid_, &st, WNOHANG) == 0; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (::waitpid(pid_, &st, WNOHANG) == 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &st, 0);
    }
    pid_ = -1;
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
};

using Result = zc::test::CommandResult;
Result RunCmd(const std::string& cmd) {
  return zc::test::RunCommand(cmd);
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

std::vector<float> ExrPixels(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  const auto& spec = in->spec();
  std::vector<float> px(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data());
  return px;
}

class Farm : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("zc_farm_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "vols");
    zc::codec::EncodeOptions o;
    o.target = 0.07;
    const auto v = zc::test::Phantom({60, 52, 44}, zc::volume::VoxelType::kU16, 4000);
    zc::codec::WriteZcv(zc::codec::Encode(v, o), P("vols/phantom.zcv"));
  }
  void TearDown() override {
    workers_.clear();
    master_.reset();
    fs::remove_all(dir_);
  }
  std::string P(const std::string& n) const { return (dir_ / n).string(); }

  // Starts a master on an ephemeral loopback port and returns HOST:PORT.
  std::string StartMaster(const std::string& extra = "",
                          const std::vector<std::string>& more = {}) {
    std::vector<std::string> args = {ZC_MASTER_PATH, "--listen", "127.0.0.1:0", "--volumes",
                                     P("vols")};
    if (!extra.empty()) {
      args.push_back("--token-file");
      args.push_back(extra);
    }
    args.insert(args.end(), more.begin(), more.end());
    master_ = std::make_unique<Process>(args, P("master.log"));
    for (int i = 0; i < 200; ++i) {
      const std::string log = ReadText(P("master.log"));
      const auto at = log.find("Listening on zc://");
      if (at != std::string::npos && log.find('\n', at) != std::string::npos) {
        address_ = log.substr(at + 18, log.find('\n', at) - at - 18);
        return address_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    ADD_FAILURE() << "master did not start: " << ReadText(P("master.log"));
    return "";
  }
  void StartWorker(const std::string& name, int threads = 1, const std::string& token = "",
                   const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = {
        ZC_WORKER_PATH,          "--master", address_, "--cache", P("cache_" + name), "--threads",
        std::to_string(threads), "--name",   name};
    if (!token.empty()) {
      args.push_back("--token-file");
      args.push_back(token);
    }
    args.insert(args.end(), extra.begin(), extra.end());
    workers_.push_back(std::make_unique<Process>(args, P("worker_" + name + ".log")));
  }
  void WaitForWorkers(size_t n) {
    for (int i = 0; i < 200; ++i) {
      const auto r = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + address_);
      if (r.status == 0 && std::count(r.out.begin(), r.out.end(), '{') >= static_cast<long>(n + 1))
        return;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ADD_FAILURE() << "workers did not join";
  }
  Result FarmRender(const std::string& out, const std::string& flags) {
    return RunCmd(std::string(ZC_CLI_PATH) + " render phantom --master " + address_ + " -o " +
                  P(out) + " " + flags);
  }
  Result LocalRender(const std::string& out, const std::string& flags) {
    return RunCmd(std::string(ZC_CLI_PATH) + " render " + P("vols/phantom.zcv") + " -o " + P(out) +
                  " " + flags);
  }

  fs::path dir_;
  std::string address_;
  std::unique_ptr<Process> master_;
  std::vector<std::unique_ptr<Process>> workers_;
};

TEST_F(Farm, FrameIsBitIdenticalToLocalRenderForSeveralTileSizes) {
  StartMaster();
  StartWorker("a");
  StartWorker("b");
  WaitForWorkers(2);
  const std::string view = "--size 96x80 --azimuth 35 --elevation 20 --shade --alpha";
  ASSERT_EQ(LocalRender("local.exr", view).status, 0);
  const auto local = ExrPixels(P("local.exr"));
  ASSERT_FALSE(local.empty());
  for (const char* tile : {"16x16", "7x5", "96x80", "1x1"}) {
    const auto r =
        FarmRender(std::string("farm_") + tile + ".exr", view + " --json --tile " + tile);
    ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master.log"));
    EXPECT_TRUE(ExrPixels(P(std::string("farm_") + tile + ".exr")) == local) << "tile " << tile;
    if (std::string(tile) == "7x5") {  // 14 × 16 tiles; who rendered them and where time went
      const auto j = nlohmann::json::parse(r.out);
      EXPECT_EQ(j["tiles"], 14 * 16);
      EXPECT_GT(j["master_seconds"].get<double>(), 0.0);
      uint32_t tiles = 0;
      for (const auto& w : j["workers"]) {
        EXPECT_TRUE(w["name"] == "a" || w["name"] == "b") << w.dump();
        tiles += w["tiles"].get<uint32_t>();
        if (w["tiles"].get<uint32_t>() > 0) {
          EXPECT_GT(w["busy_seconds"].get<double>(), 0.0);
        }
        for (const char* key : {"idle_seconds", "send_seconds", "setup_seconds"})
          EXPECT_GE(w[key].get<double>(), 0.0) << key;
      }
      // Tiles whose rays all miss the volume are filled by the master (the pixels above are
      // still bit-identical); this view has some.
      const auto background = j["background_tiles"].get<uint32_t>();
      EXPECT_GT(background, 0u);
      EXPECT_LT(background, 14u * 16u);
      EXPECT_EQ(tiles + background, 14u * 16u);
    }
  }
}

// A volume stored obliquely (LAS, rotated 25 degrees about z) renders the same frame on the
// farm as locally, background tiles included, and both images carry its affine.
TEST_F(Farm, ObliqueVolumeFrameIsBitIdenticalAndCarriesItsAffine) {
  auto v = zc::test::Phantom({60, 52, 44}, zc::volume::VoxelType::kU16, 4000);
  zc::volume::Affine m = zc::volume::AffineFromLetters("LAS", {0.8, 1.0, 1.2}, "test");
  const double c = std::cos(25 * 3.14159265358979 / 180), s = std::sin(25 * 3.14159265358979 / 180);
  for (int col = 0; col < 4; ++col) {
    const double x = m[col], y = m[4 + col];
    m[col] = c * x - s * y;
    m[4 + col] = s * x + c * y;
  }
  zc::volume::SetOrientation(v, m, zc::volume::OrientationSource::kSform);
  zc::codec::EncodeOptions o;
  o.target = 0.07;
  zc::codec::WriteZcv(zc::codec::Encode(v, o), P("vols/oblique.zcv"));
  StartMaster();
  StartWorker("a");
  WaitForWorkers(1);
  const std::string view = " --size 80x72 --view superior --zoom 1.3 --tile 8x8";
  ASSERT_EQ(RunCmd(std::string(ZC_CLI_PATH) + " render " + P("vols/oblique.zcv") + " -o " +
                   P("local.png") + view)
                .status,
            0);
  const auto r = RunCmd(std::string(ZC_CLI_PATH) + " render oblique --master " + address_ + " -o " +
                        P("farm.png") + view + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_GT(nlohmann::json::parse(r.out)["background_tiles"].get<uint32_t>(), 0u);
  EXPECT_TRUE(zc::image::ReadImage(P("farm.png")).data ==
              zc::image::ReadImage(P("local.png")).data);
  std::string local_affine, farm_affine;
  for (const auto& [k, val] : zc::image::ReadImageMetadata(P("local.png")))
    if (k == "zerocast:affine") local_affine = val;
  for (const auto& [k, val] : zc::image::ReadImageMetadata(P("farm.png")))
    if (k == "zerocast:affine") farm_affine = val;
  EXPECT_FALSE(local_affine.empty());
  EXPECT_EQ(farm_affine, local_affine);
}

// An 8-bit output (PNG, TIFF) travels as the bytes the file stores (protocol 6): the file is
// the local render's, byte for byte, and the master receives a quarter of an EXR frame's bytes.
TEST_F(Farm, EightBitOutputTravelsAsBytesAndIsTheLocalFile) {
  StartMaster();
  StartWorker("a");
  WaitForWorkers(1);
  const auto pixel_bytes = [&] {
    const auto w = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + address_);
    EXPECT_EQ(w.status, 0) << w.out;
    return nlohmann::json::parse(w.out)["workers"][0].at("pixel_bytes_received").get<uint64_t>();
  };
  for (const char* flags : {"--shade", "--alpha --shade"}) {
    const std::string view =
        std::string("--size 64x48 --azimuth 35 --elevation 20 --tile 8x8 ") + flags;
    SCOPED_TRACE(view);
    uint64_t received[3] = {};
    const char* outs[3] = {"farm.exr", "farm.png", "farm.tif"};
    for (int i = 0; i < 3; ++i) {
      const uint64_t before = pixel_bytes();
      const auto r = FarmRender(outs[i], view);
      ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master.log"));
      received[i] = pixel_bytes() - before;
    }
    // One worker gets no duplicates: the same tiles, 4 bytes a sample against 1.
    EXPECT_GT(received[1], 0u);
    EXPECT_EQ(received[0], 4 * received[1]);
    EXPECT_EQ(received[2], received[1]);
    for (const char* ext : {".png", ".tif"}) {
      ASSERT_EQ(LocalRender(std::string("local") + ext, view).status, 0);
      const auto farm = zc::image::ReadImage(P(std::string("farm") + ext));
      const auto local = zc::image::ReadImage(P(std::string("local") + ext));
      EXPECT_EQ(farm.bits, 8);
      EXPECT_EQ(farm.channels, local.channels);
      EXPECT_TRUE(farm.data == local.data) << ext;
    }
  }
}

// With --steal, workers that run dry take queued tiles from deeper queues and their holders
// drop them: frames stay bit-identical, and over several frames of small tiles with workers
// of unequal speed (1 and 2 threads) the master revokes tiles and workers report drops.
TEST_F(Farm, StealingQueuedTilesKeepsFramesBitIdentical) {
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

// The baseline the paper argues against: the volume's cells split over the workers with a cell
// server, the rest fetched from their owners while rendering. Same pixels as the compressed
// farm (and a local render) of the same file, at 100% and at 7%.
TEST_F(Farm, RedistributeFrameEqualsTheCompressedFarmFrame) {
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

// A client waits as long as its frame takes: it sends heartbeats (every 2 s), so the master's
// dead-peer timeout (5 s here: a margin for a loaded machine) does not drop it while its job
// waits 6.5 s for a worker to come.
TEST_F(Farm, ClientWaitingLongerThanThePeerTimeoutGetsItsFrame) {
  StartMaster("", {"--peer-timeout", "5"});
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(6500));
    StartWorker("late");
  });
  const auto r = FarmRender("late.png", "--size 32x32 --json");
  late.join();
  ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master.log"));
  // The job outlived the timeout at the master (its clock starts at submit, after the client
  // started, so less than the 6.5 s here).
  EXPECT_GT(nlohmann::json::parse(r.out)["master_seconds"].get<double>(), 5.0) << r.out;
  EXPECT_EQ(ReadText(P("master.log")).find("silent"), std::string::npos)
      << ReadText(P("master.log"));
}

// The same while progress keeps arriving: the client used to heartbeat only after 2 s without
// a message from the master, so a job streaming progress (every 100 ms) for longer than the
// peer timeout lost its client.
TEST_F(Farm, ClientReceivingProgressLongerThanThePeerTimeoutGetsItsFrame) {
  StartMaster("", {"--peer-timeout", "3"});
  StartWorker("w");
  WaitForWorkers(1);
  // Shaded, tiny steps, no early termination: a frame that outlasts the timeout with room to
  // spare.
  const auto r =
      FarmRender("long.png", "--size 256x256 --tile 4x4 --step 0.001 --ert 1 --shade --json");
  ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master.log"));
  // The job streamed progress for longer than the timeout (else this test proves nothing).
  EXPECT_GT(nlohmann::json::parse(r.out)["master_seconds"].get<double>(), 3.0) << r.out;
  EXPECT_EQ(ReadText(P("master.log")).find("silent"), std::string::npos)
      << ReadText(P("master.log"));
}

TEST_F(Farm, KilledWorkerMidFrameStillGivesTheSameFrame) {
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

TEST_F(Farm, RefusesBadTokensAndJunkButKeepsServing) {
  { std::ofstream(P("token")) << "  s3cret-token \n"; }
  { std::ofstream(P("wrong")) << "guess"; }
  StartMaster(P("token"));
  StartWorker("w", 1, P("token"));
  // A wrong token is refused with a message, and exit status 1.
  auto r = RunCmd(std::string(ZC_CLI_PATH) + " workers --master " + address_ + " --token-file " +
                  P("wrong"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("refused the token"), std::string::npos) << r.out;
  // Junk from the same address: random bytes, a 4 GiB length prefix, a well-framed junk protobuf.
  const auto port = static_cast<uint16_t>(std::stoi(address_.substr(address_.rfind(':') + 1)));
  for (const std::string& junk : {std::string("\x17\x03\x01garbage that is not a frame at all"),
                                  std::string("\xff\xff\xff\xff", 4),
                                  std::string("\x00\x00\x00\x05\xff\xff\xff\xff\xff", 9)}) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    ASSERT_EQ(::send(fd, junk.data(), junk.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(junk.size()));
    ::close(fd);
  }
  // The honest worker and client, from the same address, are still served.
  std::string token_flag = " --token-file " + P("token");
  for (int i = 0; i < 100; ++i) {
    r = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + address_ + token_flag);
    if (r.out.find("\"w\"") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_NE(r.out.find("\"w\""), std::string::npos) << r.out;
  r = FarmRender("ok.png", "--size 32x32" + token_flag);
  EXPECT_EQ(r.status, 0) << r.out;
  // Unknown volume: a message naming it.
  r = RunCmd(std::string(ZC_CLI_PATH) + " render nosuch --master " + address_ + " -o " +
             P("x.png") + token_flag);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("nosuch"), std::string::npos) << r.out;
}

TEST_F(Farm, LocalOnlyFlagsAreRefusedWithAFarm) {
  for (const char* flag : {"--threads 2", "--no-skip", "--dims 4,4,4"}) {
    const auto r = RunCmd(std::string(ZC_CLI_PATH) + " render phantom --master 127.0.0.1:1 -o " +
                          P("x.png") + " " + flag);
    EXPECT_EQ(r.status, 1) << flag;
    EXPECT_NE(r.out.find("local"), std::string::npos) << flag << ": " << r.out;
  }
}

TEST_F(Farm, UnreachableMasterIsAClearError) {
  const auto r =
      RunCmd(std::string(ZC_CLI_PATH) + " render phantom --master 127.0.0.1:1 -o " + P("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("cannot reach the master"), std::string::npos) << r.out;
}

TEST_F(Farm, CorruptCachedVolumeIsFetchedAgain) {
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

}  // namespace

namespace {

TEST_F(Farm, WorkerJoiningMidJobTakesTiles) {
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

TEST_F(Farm, WorkersReconnectAfterMasterRestart) {
  StartMaster();
  StartWorker("w");
  WaitForWorkers(1);
  ASSERT_EQ(FarmRender("a.png", "--size 32x32").status, 0);
  // Restart the master on the same port.
  const std::string address = address_;
  master_->Kill(SIGKILL);
  master_ = std::make_unique<Process>(
      std::vector<std::string>{ZC_MASTER_PATH, "--listen", address, "--volumes", P("vols")},
      P("master2.log"));
  for (int i = 0; i < 100 && ReadText(P("master2.log")).find("Listening") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  WaitForWorkers(1);
  // The new master numbers its jobs from 1 again: this job 1 is another view, and the worker
  // must not render it with what it kept of the old job 1 (it did: its render threads keyed
  // their per-job state on the master's job id, and the old job's Scene was freed).
  const auto r = FarmRender("b.exr", "--size 32x32 --azimuth 90 --alpha");
  ASSERT_EQ(r.status, 0) << r.out << ReadText(P("master2.log"));
  ASSERT_EQ(LocalRender("b_local.exr", "--size 32x32 --azimuth 90 --alpha").status, 0);
  EXPECT_TRUE(ExrPixels(P("b.exr")) == ExrPixels(P("b_local.exr")));
}

// Also with the network on 4 threads (--io-threads 4; the scheduling stays on one strand), a
// worker killed mid-frame and one joining: every frame still bit-identical to its local render.
TEST_F(Farm, NetworkOnSeveralThreadsKeepsEveryFrameExact) {
  StartMaster("", {"--io-threads", "4", "--steal"});
  StartWorker("a");
  StartWorker("b", 2);
  WaitForWorkers(2);
  std::vector<std::thread> clients;
  std::vector<Result> results(8);
  const auto view = [](int c) {
    return "--size 48x40 --tile 4x4 --alpha --step 0.2 --azimuth " + std::to_string(c * 45);
  };
  for (int c = 0; c < 8; ++c)
    clients.emplace_back(
        [&, c] { results[c] = FarmRender("n" + std::to_string(c) + ".exr", view(c)); });
  StartWorker("c");  // joins while the jobs run
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  workers_.front()->Kill(SIGKILL);  // and "a" dies mid-job
  for (auto& t : clients) t.join();
  const auto w = RunCmd(std::string(ZC_CLI_PATH) + " workers --json --master " + address_);
  ASSERT_EQ(w.status, 0) << w.out;
  const auto j = nlohmann::json::parse(w.out);
  EXPECT_EQ(j.at("master").at("io_threads"), 4);
  EXPECT_GT(j["master"].at("messages_handled").get<uint64_t>(), 0u);
  for (int c = 0; c < 8; ++c) {
    ASSERT_EQ(results[c].status, 0) << results[c].out << ReadText(P("master.log"));
    ASSERT_EQ(LocalRender("m" + std::to_string(c) + ".exr", view(c)).status, 0);
    EXPECT_TRUE(ExrPixels(P("n" + std::to_string(c) + ".exr")) ==
                ExrPixels(P("m" + std::to_string(c) + ".exr")))
        << "client " << c;
  }
}

TEST_F(Farm, TenConcurrentClientsEachGetTheirFrame) {
  StartMaster();
  StartWorker("a");
  StartWorker("b");
  WaitForWorkers(2);
  std::vector<std::thread> clients;
  std::vector<Result> results(10);
  for (int c = 0; c < 10; ++c)
    clients.emplace_back([&, c] {
      results[c] = FarmRender("c" + std::to_string(c) + ".exr",
                              "--size 40x32 --alpha --azimuth " + std::to_string(c * 36));
    });
  for (auto& t : clients) t.join();
  for (int c = 0; c < 10; ++c) {
    ASSERT_EQ(results[c].status, 0) << results[c].out;
    ASSERT_EQ(LocalRender("l" + std::to_string(c) + ".exr",
                          "--size 40x32 --alpha --azimuth " + std::to_string(c * 36))
                  .status,
              0);
    EXPECT_TRUE(ExrPixels(P("c" + std::to_string(c) + ".exr")) ==
                ExrPixels(P("l" + std::to_string(c) + ".exr")))
        << "client " << c;
  }
}

TEST_F(Farm, CancelStopsAJobAndFreesTheWorkers) {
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

}  // namespace

namespace {

// A worker forgets the jobs that ended (protocol 6): the master names them in the worker's
// next batch, so after five frames it keeps the last one's scene, not all five (a daemon
// rendering an animation kept every frame's scene and tables before).
TEST_F(Farm, WorkersForgetEndedJobs) {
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

// A float RGBA frame larger than one 64 MiB message arrives in bands, bit-identical.
TEST_F(Farm, FrameLargerThanOneMessage) {
  StartMaster();
  StartWorker("a", 2);
  WaitForWorkers(1);
  const std::string view = "--size 2400x2400 --alpha --step 8 --tile 200x200";
  const auto r = FarmRender("big.exr", view);
  ASSERT_EQ(r.status, 0) << r.out;
  ASSERT_EQ(LocalRender("big_local.exr", view).status, 0);
  const auto farm = ExrPixels(P("big.exr"));
  EXPECT_EQ(farm.size(), size_t{2400} * 2400 * 4);
  EXPECT_TRUE(farm == ExrPixels(P("big_local.exr")));
}

}  // namespace

namespace {

TEST_F(Farm, WorkerCacheEvictsTheLeastRecentlyUsedVolume) {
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
