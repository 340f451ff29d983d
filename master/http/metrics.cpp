#include "master/http/metrics.h"

#include <cstdio>
#include <sstream>

namespace zc::master::http {
namespace {

std::string LabelValue(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '\\' || c == '"') out.push_back('\\');
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out.push_back(c);
  }
  return out;
}

std::string Number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void Header(std::ostringstream& out, const char* name, const char* type, const char* help) {
  out << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n';
}

// One series per connected worker; the address keeps two workers of one name apart.
void PerWorker(std::ostringstream& out, const nlohmann::json& workers, const char* name,
               const char* help, const char* key) {
  Header(out, name, "counter", help);
  for (const auto& w : workers.value("workers", nlohmann::json::array()))
    out << name << "{worker=\"" << LabelValue(w.value("name", "")) << "\",address=\""
        << LabelValue(w.value("address", "")) << "\"} " << Number(w.value(key, 0.0)) << '\n';
}

}  // namespace

void FrameStats::Add(const FrameFinished& frame) {
  ++frames_;
  seconds_sum_ += frame.seconds;
  for (size_t i = 0; i < kBucketSeconds.size(); ++i)
    if (frame.seconds <= kBucketSeconds[i]) ++buckets_[i];
  for (const std::string& w : frame.workers) ++frames_by_worker_[w];
}

std::string PrometheusText(const nlohmann::json& workers, const nlohmann::json& jobs,
                           const FrameStats& frames) {
  std::ostringstream out;
  PerWorker(out, workers, "zerocast_worker_tiles_total", "Tiles whose result the master used.",
            "tiles_done");
  PerWorker(out, workers, "zerocast_worker_pixel_bytes_total",
            "Bytes of tile pixels received from the worker.", "pixel_bytes_received");
  PerWorker(out, workers, "zerocast_worker_volume_bytes_total",
            "Bytes of volume files sent to the worker.", "volume_bytes_sent");
  PerWorker(out, workers, "zerocast_worker_busy_seconds_total",
            "Seconds the worker's threads spent rendering tiles.", "busy_seconds");
  PerWorker(out, workers, "zerocast_worker_idle_seconds_total",
            "Seconds the worker's threads waited for tiles.", "idle_seconds");

  Header(out, "zerocast_worker_frames_total", "counter",
         "Finished frames the worker rendered at least one tile of (by worker name).");
  for (const auto& [name, n] : frames.frames_by_worker())
    out << "zerocast_worker_frames_total{worker=\"" << LabelValue(name) << "\"} " << n << '\n';

  Header(out, "zerocast_worker_tiles_after_job_end_total", "counter",
         "Tile results for jobs that had already ended: cancelled (an obsolete camera) or "
         "finished (by name).");
  for (const auto& [name, n] : frames.tiles_after_job_ended())
    out << "zerocast_worker_tiles_after_job_end_total{worker=\"" << LabelValue(name) << "\"} " << n
        << '\n';

  Header(out, "zerocast_workers", "gauge", "Workers connected.");
  out << "zerocast_workers " << workers.value("workers", nlohmann::json::array()).size() << '\n';
  uint64_t pending_tiles = 0;
  const auto job_list = jobs.value("jobs", nlohmann::json::array());
  for (const auto& j : job_list)
    pending_tiles += j.value("tiles_total", uint64_t{0}) - j.value("tiles_done", uint64_t{0});
  Header(out, "zerocast_queue_jobs", "gauge", "Jobs submitted and not finished.");
  out << "zerocast_queue_jobs " << job_list.size() << '\n';
  Header(out, "zerocast_queue_tiles", "gauge", "Tiles of those jobs not yet rendered.");
  out << "zerocast_queue_tiles " << pending_tiles << '\n';

  Header(out, "zerocast_frames_total", "counter", "Frames finished.");
  out << "zerocast_frames_total " << frames.frames() << '\n';
  Header(out, "zerocast_frame_seconds", "histogram",
         "Seconds from a job's submit to its last tile.");
  for (size_t i = 0; i < FrameStats::kBucketSeconds.size(); ++i)
    out << "zerocast_frame_seconds_bucket{le=\"" << Number(FrameStats::kBucketSeconds[i]) << "\"} "
        << frames.buckets()[i] << '\n';
  out << "zerocast_frame_seconds_bucket{le=\"+Inf\"} " << frames.frames() << '\n';
  out << "zerocast_frame_seconds_sum " << Number(frames.seconds_sum()) << '\n';
  out << "zerocast_frame_seconds_count " << frames.frames() << '\n';
  return out.str();
}

}  // namespace zc::master::http
