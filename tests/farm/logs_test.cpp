// What the daemons log (spdlog on stderr): timestamps and levels, one line per job event, and
// nothing per client command or per rescan at the default level; --log-level.
#include <regex>
#include <sstream>

#include "tests/farm/farm_processes.h"

namespace zc::test {
namespace {

class FarmLogs : public FarmProcesses {};

std::vector<std::string> LinesOf(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST_F(FarmLogs, OneLinePerJobEventWithTimestampsAndNoPerCommandNoise) {
  { std::ofstream(P("vols/junk.zcv")) << "not a volume"; }
  StartMaster();
  StartWorker("w");
  WaitForWorkers(1);
  for (const char* what : {"volumes", "volumes", "workers", "jobs"})
    ASSERT_EQ(RunCmd(std::string(ZC_CLI_PATH) + " " + what + " --master " + address_).status, 0);
  ASSERT_EQ(FarmRender("a.png", "--size 32x32").status, 0);
  ASSERT_EQ(RunCmd(std::string(ZC_CLI_PATH) + " volumes --master " + address_).status, 0);
  const std::string log = ReadText(P("master.log"));
  EXPECT_NE(log.find("info    zerocast-master: job 1 submitted by "), std::string::npos) << log;
  EXPECT_NE(log.find(": phantom.zcv 32x32, 4 tiles"), std::string::npos) << log;
  EXPECT_EQ(Count(log, "job 1 done in "), 1u) << log;
  EXPECT_NE(log.find("worker w (1 threads) joined from"), std::string::npos) << log;
  EXPECT_NE(log.find("--io-threads auto: "), std::string::npos) << log;
  EXPECT_EQ(Count(log, "skipping "), 1u) << log;  // three rescans, said once
  EXPECT_NE(log.find("junk.zcv"), std::string::npos) << log;
  EXPECT_EQ(log.find("between frames"), std::string::npos) << log;  // clients hanging up
  // Every line but the address on stdout is the log's: UTC timestamp, level, program.
  const std::regex line(
      R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z (debug|info|warning|error) +zerocast-master: .+)");
  for (const auto& l : LinesOf(log))
    if (l.rfind("Listening on ", 0) != 0) EXPECT_TRUE(std::regex_match(l, line)) << l;
  const std::string worker_log = ReadText(P("worker_w.log"));
  EXPECT_NE(worker_log.find("info    zerocast-worker: w: connected to "), std::string::npos)
      << worker_log;
}

TEST_F(FarmLogs, DebugShowsTheHangUpsAndABadLevelIsAClearError) {
  StartMaster("", {"--log-level", "debug", "--io-threads", "2"});
  ASSERT_EQ(RunCmd(std::string(ZC_CLI_PATH) + " workers --master " + address_).status, 0);
  std::string log;
  for (int i = 0; i < 100 && log.find("between frames") == std::string::npos; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    log = ReadText(P("master.log"));
  }
  EXPECT_NE(log.find("debug   zerocast-master: connection "), std::string::npos) << log;
  EXPECT_NE(log.find("closed by peer between frames"), std::string::npos) << log;
  EXPECT_EQ(log.find("--io-threads auto"), std::string::npos) << log;  // it was given
  auto r = RunCmd(std::string(ZC_MASTER_PATH) + " --log-level loud --volumes " + P("vols") +
                  " --listen 127.0.0.1:0");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--log-level 'loud': expected one of debug, info"), std::string::npos)
      << r.out;
  r = RunCmd(std::string(ZC_WORKER_PATH) + " --log-level loud --master 127.0.0.1:1 --cache " +
             P("c"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--log-level 'loud'"), std::string::npos) << r.out;
  r = RunCmd(std::string(ZC_MASTER_PATH) + " --io-threads many --volumes " + P("vols") +
             " --listen 127.0.0.1:0");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("--io-threads"), std::string::npos) << r.out;
}

// `zerocast workers` for three workers: an aligned table within 120 columns, short numbers.
TEST_F(FarmLogs, WorkersTableFitsAndKeepsItsColumns) {
  StartMaster();
  for (const char* name : {"lab-pc-01", "lab-pc-02", "lab-pc-03"}) StartWorker(name);
  WaitForWorkers(3);
  ASSERT_EQ(FarmRender("a.png", "--size 64x64").status, 0);
  const auto r = RunCmd(std::string(ZC_CLI_PATH) + " workers --master " + address_);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto lines = LinesOf(r.out);
  ASSERT_EQ(lines.size(), 5u) << r.out;  // the master's line, the header, three workers
  EXPECT_EQ(lines[1].rfind("NAME", 0), 0u) << r.out;
  for (const auto& l : lines) {
    EXPECT_LE(l.size(), 120u) << l;
    EXPECT_NE(l.back(), ' ') << l;
  }
  EXPECT_FALSE(std::regex_search(r.out, std::regex(R"(\d*\.\d{4,})"))) << r.out;
  // Samples per second with a prefix ("24.4 M"), not 17 digits.
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(\d [kMG]  )"))) << r.out;
}

}  // namespace
}  // namespace zc::test
