// The client's progress line on a real terminal (a pseudo-terminal): a cancelled job ends its
// line with "cancelled" (not a jump to 100%), a finished one at 100%, and every redraw clears
// what a longer previous line left.
#include <pty.h>

#include <cerrno>

#include "tests/farm/farm_processes.h"

namespace zc::test {
namespace {

class FarmProgress : public FarmProcesses {};

// Runs `args` with stdin, stdout and stderr on a new pseudo-terminal; its exit status and all
// it wrote there.
Result RunOnTerminal(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  int terminal = -1;
  const pid_t pid = ::forkpty(&terminal, nullptr, nullptr, nullptr);
  if (pid == 0) {
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  Result r;
  if (pid < 0) return r;
  char buffer[4096];
  while (true) {
    const ssize_t n = ::read(terminal, buffer, sizeof buffer);
    if (n > 0) {
      r.out.append(buffer, static_cast<size_t>(n));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      break;  // EIO once the child and its terminal are gone
    }
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(terminal);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

TEST_F(FarmProgress, ACancelShowsCancelledAndAFinishedFrameEndsAt100) {
  StartMaster();
  StartWorker("w");
  WaitForWorkers(1);
  Result slow;
  std::thread t([&] {
    slow = RunOnTerminal({ZC_CLI_PATH, "render", "phantom", "--master", address_, "-o",
                          P("slow.png"), "--size", "512x512", "--tile", "32x32", "--step", "0.01"});
  });
  std::string id;
  for (int i = 0; i < 200 && id.empty(); ++i) {
    const auto jobs = nlohmann::json::parse(
        RunCmd(std::string(ZC_CLI_PATH) + " jobs --json --master " + address_).out);
    // Wait until it has drawn some progress (a tile done besides the background).
    if (!jobs.at("jobs").empty() &&
        jobs["jobs"][0].at("tiles_done") > jobs["jobs"][0].at("background_tiles"))
      id = std::to_string(jobs["jobs"][0].at("id").get<uint64_t>());
    else
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_FALSE(id.empty());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // a redraw or two
  EXPECT_EQ(RunCmd(std::string(ZC_CLI_PATH) + " cancel " + id + " --master " + address_).status, 0);
  t.join();
  EXPECT_EQ(slow.status, 1) << slow.out;
  EXPECT_NE(slow.out.find("farm render ["), std::string::npos) << slow.out;
  EXPECT_NE(slow.out.find(" cancelled\x1b[K\r\n"), std::string::npos) << slow.out;
  EXPECT_EQ(slow.out.find("100%"), std::string::npos) << slow.out;
  // Each draw begins at the line's start and clears its rest.
  for (size_t at = slow.out.find("\rfarm render ["); at != std::string::npos;
       at = slow.out.find("\rfarm render [", at + 1))
    EXPECT_NE(slow.out.find("\x1b[K", at), std::string::npos);

  const auto done = RunOnTerminal({ZC_CLI_PATH, "render", "phantom", "--master", address_, "-o",
                                   P("done.png"), "--size", "64x64"});
  EXPECT_EQ(done.status, 0) << done.out;
  EXPECT_NE(done.out.find("100%"), std::string::npos) << done.out;
  EXPECT_NE(done.out.find("wrote " + P("done.png")), std::string::npos) << done.out;
  EXPECT_EQ(done.out.find("cancelled"), std::string::npos) << done.out;
}

}  // namespace
}  // namespace zc::test
