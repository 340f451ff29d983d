#include "master/http/metrics.h"

#include <gtest/gtest.h>

namespace zc::master::http {
namespace {

TEST(Metrics, HistogramBucketsAreCumulative) {
  FrameStats stats;
  stats.Add({1, 8, 8, 0.02, 4, {"a", "b"}});
  stats.Add({2, 8, 8, 3.0, 4, {"a"}});
  EXPECT_EQ(stats.frames(), 2u);
  EXPECT_EQ(stats.buckets()[0], 0u);  // ≤ 0.01
  EXPECT_EQ(stats.buckets()[1], 1u);  // ≤ 0.025
  EXPECT_EQ(stats.buckets()[8], 2u);  // ≤ 5
  EXPECT_EQ(stats.frames_by_worker().at("a"), 2u);
  EXPECT_EQ(stats.frames_by_worker().at("b"), 1u);
}

TEST(Metrics, WorkersAndQueueComeFromTheListings) {
  const auto workers = nlohmann::json::parse(R"({"workers": [
      {"name": "w\"1", "address": "127.0.0.1:5", "tiles_done": 7, "busy_seconds": 1.5,
       "idle_seconds": 0.25, "pixel_bytes_received": 300, "volume_bytes_sent": 9}]})");
  const auto jobs = nlohmann::json::parse(
      R"({"jobs": [{"tiles_done": 3, "tiles_total": 10}, {"tiles_done": 0, "tiles_total": 4}]})");
  FrameStats stats;
  stats.Add({1, 8, 8, 0.5, 4, {"w\"1"}});
  stats.AddTileAfterJobEnded("w\"1");
  stats.AddTileAfterJobEnded("w\"1");
  const std::string text = PrometheusText(workers, jobs, stats);
  EXPECT_NE(text.find("zerocast_worker_tiles_total{worker=\"w\\\"1\",address=\"127.0.0.1:5\"} 7\n"),
            std::string::npos)
      << text;
  EXPECT_NE(
      text.find(
          "zerocast_worker_busy_seconds_total{worker=\"w\\\"1\",address=\"127.0.0.1:5\"} 1.5\n"),
      std::string::npos);
  EXPECT_NE(text.find("zerocast_worker_tiles_after_job_end_total{worker=\"w\\\"1\"} 2\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("zerocast_queue_jobs 2\n"), std::string::npos);
  EXPECT_NE(text.find("zerocast_queue_tiles 11\n"), std::string::npos);
  EXPECT_NE(text.find("zerocast_frame_seconds_bucket{le=\"+Inf\"} 1\n"), std::string::npos);
  EXPECT_NE(text.find("zerocast_frame_seconds_bucket{le=\"0.5\"} 1\n"), std::string::npos);
  EXPECT_NE(text.find("zerocast_frame_seconds_bucket{le=\"0.25\"} 0\n"), std::string::npos);
}

}  // namespace
}  // namespace zc::master::http
