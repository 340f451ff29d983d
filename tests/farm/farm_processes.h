// The farm with real processes on loopback (ephemeral ports): zerocast-master, workers and the
// zerocast client, exactly as a user runs them. No mocks. The fixture of every suite in
// tests/farm/*_test.cpp but the scheduler's and the job spec's.
#pragma once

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
#include "tests/support/run_command.h"
#include "tests/support/test_volumes.h"

extern char** environ;

namespace zc::test {

namespace fs = std::filesystem;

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
inline Result RunCmd(const std::string& cmd) {
  return zc::test::RunCommand(cmd);
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

inline std::vector<float> ExrPixels(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  const auto& spec = in->spec();
  std::vector<float> px(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data());
  return px;
}

class FarmProcesses : public ::testing::Test {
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
      if (r.status == 0) {
        const auto listing = nlohmann::json::parse(r.out, nullptr, false);
        if (listing.is_object() && listing.contains("workers") && listing["workers"].size() >= n)
          return;
      }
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

}  // namespace zc::test
