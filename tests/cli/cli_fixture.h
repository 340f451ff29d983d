// The fixture of the tests that run the real `zerocast` binary as a user would, on files the
// test writes (cli_test.cpp, sequence_cli_test.cpp).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/support/run_command.h"

namespace zc::test {

namespace fs = std::filesystem;

using Result = CommandResult;

inline Result RunCli(const std::string& args) {
  return RunCommand(std::string(ZC_CLI_PATH) + " " + args);
}

// The JSON object a --json command printed on stdout, past any "note: ..." lines on stderr.
inline nlohmann::json JsonOf(const std::string& out) {
  const size_t at = out.compare(0, 1, "{") == 0 ? 0 : out.find("\n{") + 1;
  return nlohmann::json::parse(out.substr(at));
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("zc_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

// A file's bytes (a missing file reads as none).
inline std::string FileBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

}  // namespace zc::test
