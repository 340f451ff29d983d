#include "client/farm_listings.h"

#include <gtest/gtest.h>

#include <regex>
#include <sstream>

namespace zc::client {
namespace {

using Json = nlohmann::json;

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// No number with more than 4 significant digits but whole counts (tiles, ids, ports): the
// 17-digit floats of the old key=value dump are gone.
void ExpectShortNumbers(const std::string& text) {
  const std::regex long_fraction(R"(\d*\.\d{4,})"), long_mantissa(R"(\d{5,}\.\d)");
  EXPECT_FALSE(std::regex_search(text, long_fraction)) << text;
  EXPECT_FALSE(std::regex_search(text, long_mantissa)) << text;
}

Json Worker(const std::string& name, double speed, const std::string& cells) {
  return {{"name", name},
          {"host", "lab-pc-17.example.org"},
          {"address", "10.20.30.140:53124"},
          {"threads", 16},
          {"tiles_done", 123456},
          {"tiles_late", 12},
          {"tiles_in_flight", 128},
          {"tiles_revoked", 3},
          {"tiles_dropped", 1},
          {"jobs_held", 2},
          {"busy_seconds", 12345.678901234},
          {"idle_seconds", 0.0123456789},
          {"send_seconds", 1.5},
          {"setup_seconds", 0.25},
          {"volume_bytes_sent", 44123456},
          {"pixel_bytes_received", 987654321},
          {"measured_samples_per_second", speed},
          {"cell_server", cells},
          {"connected_seconds", 86399.999}};
}

// Three workers, one with a cell server: lines within 120 columns, columns in their order,
// human units.
TEST(FarmListings, WorkersAreATableThatFits120Columns) {
  const Json listing = {
      {"master", {{"io_threads", 4}, {"messages_handled", 1234567}, {"serial_seconds", 1.23456}}},
      {"workers",
       {Worker("lab-pc-17-w1", 24386887.813965302, ""),
        Worker("lab-pc-17-w2", 86e6, "10.20.30.140:40001"), Worker("w3", 115e6, "")}}};
  const std::string text = WorkersText(listing);
  const auto lines = Lines(text);
  ASSERT_EQ(lines.size(), 5u) << text;
  for (const auto& line : lines) {
    EXPECT_LE(line.size(), 120u) << line;
    EXPECT_NE(line.back(), ' ') << line;
  }
  EXPECT_EQ(lines[0], "master: 4 network threads, 1.23 M messages handled in 1.23 s");
  const std::string header = lines[1];
  size_t at = 0;
  for (const char* column : {"NAME", "THR", "SAMPLES/S", "TILES", "LATE", "OUT", "BUSY", "IDLE",
                             "SENT", "UP", "ADDRESS", "CELLS"}) {
    const size_t next = header.find(column, at);
    ASSERT_NE(next, std::string::npos) << column << " in " << header;
    at = next;
  }
  EXPECT_NE(lines[2].find("24.4 M"), std::string::npos) << lines[2];
  EXPECT_NE(lines[2].find("44.1 MB"), std::string::npos) << lines[2];
  EXPECT_NE(lines[2].find("3 h 26 min"), std::string::npos) << lines[2];
  EXPECT_NE(lines[2].find("12.3 ms"), std::string::npos) << lines[2];
  EXPECT_NE(lines[2].find("1 d 0 h"), std::string::npos) << lines[2];
  EXPECT_NE(lines[3].find("10.20.30.140:40001"), std::string::npos) << lines[3];
  EXPECT_EQ(lines[2].find(":53124"), std::string::npos) << lines[2];  // the ephemeral port
  // Without a cell server on the farm, no CELLS column.
  const std::string plain =
      WorkersText({{"workers", {Worker("w1", 1e6, ""), Worker("w2", 2e6, "")}}});
  EXPECT_EQ(plain.find("CELLS"), std::string::npos) << plain;
  EXPECT_NE(plain.find("10.20.30.140\n"), std::string::npos) << plain;
  ExpectShortNumbers(text);
  // Right-aligned numbers end in the same column.
  EXPECT_EQ(lines[2].find("123456") + 6, lines[4].find("123456") + 6);
  EXPECT_EQ(WorkersText({{"workers", Json::array()}}), "no workers connected\n");
}

TEST(FarmListings, JobsAndOneJob) {
  const Json done = {{"id", 12},
                     {"state", "done"},
                     {"client", "alice@lab-pc-03"},
                     {"volume", "visible-man.zcv"},
                     {"width", 512},
                     {"height", 1024},
                     {"tiles_done", 8192},
                     {"tiles_total", 8192},
                     {"background_tiles", 3000},
                     {"submitted_at", "2026-12-21T20:41:07.250Z"},
                     {"started_at", "2026-12-21T20:41:07.300Z"},
                     {"ended_at", "2026-12-21T20:41:09.100Z"},
                     {"seconds", 1.85012345},
                     {"frame_seconds", 1.8},
                     {"workers",
                      {{{"name", "w1"}, {"tiles", 3000}},
                       {{"name", "w2"}, {"tiles", 2192}},
                       {{"name", "w3"}, {"tiles", 0}}}},
                     {"message", ""}};
  Json queued = done;
  queued["id"] = 13;
  queued["state"] = "queued";
  queued["tiles_done"] = 3000;
  queued["started_at"] = nullptr;
  queued["ended_at"] = nullptr;
  queued["workers"] = Json::array();
  const std::string text = JobsText({{"jobs", {queued, done}}}, true);
  const auto lines = Lines(text);
  ASSERT_EQ(lines.size(), 3u) << text;
  for (const auto& line : lines) EXPECT_LE(line.size(), 120u) << line;
  EXPECT_EQ(lines[0].rfind("ID  STATE", 0), 0u) << lines[0];
  EXPECT_NE(lines[1].find("queued"), std::string::npos);
  EXPECT_NE(lines[1].find("3000/8192"), std::string::npos);
  EXPECT_NE(lines[2].find("done"), std::string::npos);
  EXPECT_NE(lines[2].find("512x1024"), std::string::npos);
  EXPECT_NE(lines[2].find("1.85 s"), std::string::npos);
  EXPECT_NE(lines[2].find("w1,w2,w3"), std::string::npos);
  ExpectShortNumbers(text);
  EXPECT_EQ(JobsText({{"jobs", Json::array()}}, false),
            "no queued or running jobs (--all shows ended ones)\n");
  // An older master's listing (five keys): dashes, no crash.
  EXPECT_NE(JobsText({{"jobs",
                       {{{"id", 1},
                         {"volume", "v.zcv"},
                         {"tiles_done", 1},
                         {"tiles_total", 4},
                         {"client", "zerocast"}}}}},
                     false)
                .find("v.zcv"),
            std::string::npos);

  const std::string one = JobText(done);
  EXPECT_EQ(one.rfind("job 12: done\n", 0), 0u) << one;
  EXPECT_NE(one.find("8192 of 8192 done (3000 background"), std::string::npos) << one;
  EXPECT_NE(one.find("w1 (3000 tiles), w2 (2192 tiles), w3 (0 tiles)"), std::string::npos) << one;
  EXPECT_NE(one.find("1.8 s rendering"), std::string::npos) << one;
  EXPECT_EQ(one.find("message"), std::string::npos) << one;
}

TEST(FarmListings, VolumesWithTheirSize) {
  const std::string sha(64, 'a');
  const std::string text =
      VolumesText({{"volumes", {{{"name", "head.zcv"}, {"sha256", sha}, {"bytes", 44123456}}}}});
  EXPECT_EQ(text, "NAME         SIZE  SHA-256\nhead.zcv  44.1 MB  " + sha + "\n");
  EXPECT_EQ(VolumesText({{"volumes", Json::array()}}), "no volumes\n");
}

TEST(FarmListings, TimesAreShownInLocalTime) {
  ::setenv("TZ", "UTC", 1);
  ::tzset();
  EXPECT_EQ(LocalTime("2026-12-21T20:41:07.250Z"), "2026-12-21 20:41:07");
  EXPECT_EQ(LocalTime(nullptr), "-");
}

}  // namespace
}  // namespace zc::client
