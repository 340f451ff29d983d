// Connections to the master: the handshake (bad tokens, junk), clients that wait long, an
// unreachable master, workers reconnecting after a master restart.
#include "tests/farm/farm_processes.h"

namespace zc::test {
namespace {

class FarmConnections : public FarmProcesses {};

TEST_F(FarmConnections, RefusesBadTokensAndJunkButKeepsServing) {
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

// A client waits as long as its frame takes: it sends heartbeats (every 2 s), so the master's
// dead-peer timeout (5 s here: a margin for a loaded machine) does not drop it while its job
// waits 6.5 s for a worker to come.
TEST_F(FarmConnections, ClientWaitingLongerThanThePeerTimeoutGetsItsFrame) {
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
TEST_F(FarmConnections, ClientReceivingProgressLongerThanThePeerTimeoutGetsItsFrame) {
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

// A farm without workers: the client says it waits, and --timeout gives up with the state of
// the job; once a worker joins, a render ends with the file it wrote.
TEST_F(FarmConnections, WithoutWorkersTheClientSaysItWaitsAndTimesOut) {
  StartMaster();
  auto r = FarmRender("none.png", "--size 32x32 --timeout 2");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("queued: waiting for workers (0 connected)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--timeout: no frame after 2 s ("), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0 workers connected)"), std::string::npos) << r.out;
  EXPECT_EQ(RunCmd(std::string(ZC_CLI_PATH) + " render " + P("vols/phantom.zcv") + " -o " +
                   P("x.png") + " --timeout 2")
                .status,
            1);  // a local render has nothing to time out on
  StartWorker("w");
  WaitForWorkers(1);
  r = FarmRender("some.png", "--size 32x32 --timeout 60");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("wrote " + P("some.png")), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("waiting for workers"), std::string::npos) << r.out;
}

TEST_F(FarmConnections, UnreachableMasterIsAClearError) {
  const auto r =
      RunCmd(std::string(ZC_CLI_PATH) + " render phantom --master 127.0.0.1:1 -o " + P("x.png"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("cannot reach the master"), std::string::npos) << r.out;
}

TEST_F(FarmConnections, WorkersReconnectAfterMasterRestart) {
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

}  // namespace
}  // namespace zc::test
