// A worker's cell port (--peers) under hostile use: the real zerocast-worker process, real
// sockets on loopback.
#include "common/redist/cell_peer.h"
#include "tests/farm/farm_processes.h"

namespace zc::test {
namespace {

class FarmCellPort : public FarmProcesses {};

// A field of /proc/PID/status ("Threads", "VmSize" in kB), or -1.
long ProcStatus(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
  return -1;
}

uint16_t CellPortOf(const std::string& log_path) {
  for (int i = 0; i < 400; ++i) {
    const std::string log = ReadText(log_path);
    const std::string mark = "serving cells to peers on 127.0.0.1:";
    if (const auto at = log.find(mark); at != std::string::npos)
      return static_cast<uint16_t>(std::stoi(log.substr(at + mark.size())));
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  return 0;
}

// Issue 23, item 2: connect/close cycles used to leave a thread (and its stack) behind each,
// until the worker died. 2000 cycles, half of them after reading the challenge: the worker's
// threads and address space stay bounded, it still serves a peer with the token and refuses
// one without.
TEST_F(FarmCellPort, ThousandsOfConnectionsLeaveNoThreadsBehind) {
  { std::ofstream(P("token")) << "s3cret"; }
  StartMaster(P("token"));
  // One malloc arena: the address space then grows with threads' stacks, not with the arenas
  // glibc makes for threads running at once (up to 8 per core, 64 MiB each).
  ::setenv("MALLOC_ARENA_MAX", "1", 1);
  StartWorker("w", 1, P("token"), {"--peers", "127.0.0.1:0"});
  ::unsetenv("MALLOC_ARENA_MAX");
  const uint16_t port = CellPortOf(P("worker_w.log"));
  ASSERT_NE(port, 0) << ReadText(P("worker_w.log"));
  const pid_t pid = workers_.back()->pid();
  for (int i = 0; i < 400 && ReadText(P("worker_w.log")).find("connected to") == std::string::npos;
       ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  const long threads_before = ProcStatus(pid, "Threads");
  ASSERT_GT(threads_before, 0);
  auto cycles = [&](int count) {
    for (int i = 0; i < count; ++i) {
      const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
      sockaddr_in a{};
      a.sin_family = AF_INET;
      a.sin_port = htons(port);
      a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0) << "cycle " << i;
      if (i % 2 == 1) {
        char challenge[64];
        timeval tv{5, 0};
        ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
        EXPECT_GT(::recv(fd, challenge, sizeof challenge, 0), 0) << "cycle " << i;
      }
      ::close(fd);
    }
    // The last connections' threads end as their peers' EOF arrives.
    for (int i = 0; i < 400 && ProcStatus(pid, "Threads") > threads_before + 2; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
  };
  // A thread left behind per connection would add its 8 MiB stack each (16 GB); glibc keeps
  // a cache of 40 MiB of stacks for threads to come.
  const long vm_before = ProcStatus(pid, "VmSize");
  cycles(1000);
  const long vm_middle = ProcStatus(pid, "VmSize");
  cycles(1000);
  const long vm_end = ProcStatus(pid, "VmSize");
  EXPECT_LE(ProcStatus(pid, "Threads"), threads_before + 2);
  EXPECT_LT(vm_end - vm_before, 256 * 1024)
      << vm_before << " kB before, " << vm_middle << " kB after 1000 cycles, " << vm_end
      << " kB after 2000";
  std::printf(
      "worker threads %ld before, %ld after; VmSize %ld kB before, %ld after 1000 "
      "cycles, %ld after 2000\n",
      threads_before, ProcStatus(pid, "Threads"), vm_before, vm_middle, vm_end);
  // Still serving: the token opens it, another does not.
  EXPECT_NO_THROW(redist::CellClient({"127.0.0.1", port}, "s3cret", "peer"));
  try {
    redist::CellClient({"127.0.0.1", port}, "guess", "peer");
    ADD_FAILURE() << "a wrong token opened the cell port";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("wrong token"), std::string::npos) << e.what();
  }
  EXPECT_EQ(::kill(pid, 0), 0) << ReadText(P("worker_w.log"));
}

}  // namespace
}  // namespace zc::test
