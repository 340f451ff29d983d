#include "master/listings.h"

#include <ctime>

#include "common/net/address.h"

namespace zc::master {

std::string IsoTime(WallClock::time_point t) {
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
  const std::time_t seconds = static_cast<std::time_t>(ms / 1000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[80];  // room for any int the format could meet
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(ms % 1000));
  return text;
}

nlohmann::json ListWorkers(const PeerRegistry& peers, const farm::TileScheduler& scheduler,
                           const MasterCounters& counters, Clock::time_point now) {
  nlohmann::json j;
  j["master"] = {{"io_threads", counters.io_threads},
                 {"messages_handled", counters.messages_handled},
                 {"serial_seconds", counters.serial_seconds}};
  j["workers"] = nlohmann::json::array();
  for (const auto& [id, w] : peers.workers()) {
    const auto stats = scheduler.WorkerStatsOf(id);
    const std::string cell_server =
        w->cell_server.port()
            ? net::HostPort{w->cell_server.host(), static_cast<uint16_t>(w->cell_server.port())}
                  .ToString()
            : "";
    j["workers"].push_back(
        {{"name", w->name},
         {"host", w->host},
         {"address", w->address},
         {"threads", w->threads},
         {"tiles_done", stats.tiles_done},
         {"tiles_late", stats.tiles_late},
         {"tiles_in_flight", stats.in_flight},
         {"tiles_revoked", w->tiles_revoked},
         {"tiles_dropped", w->tiles_dropped},
         {"jobs_held", w->jobs_held},
         {"busy_seconds", stats.busy_seconds},
         {"idle_seconds", w->idle_seconds},
         {"send_seconds", w->send_seconds},
         {"setup_seconds", w->setup_seconds},
         {"volume_bytes_sent", w->volume_bytes_sent},
         {"pixel_bytes_received", w->pixel_bytes_received},
         {"measured_samples_per_second", w->measured_speed},
         {"cell_server", cell_server},
         {"connected_seconds", std::chrono::duration<double>(now - w->connected).count()}});
  }
  return j;
}

nlohmann::json JobJson(const JobRecord& job) {
  const auto when = [](const std::optional<WallClock::time_point>& t) {
    return t ? nlohmann::json(IsoTime(*t)) : nlohmann::json(nullptr);
  };
  nlohmann::json workers = nlohmann::json::array();
  for (const auto& w : job.workers) workers.push_back({{"name", w.name}, {"tiles", w.tiles}});
  return {{"id", job.id},
          {"state", JobStateName(job.state)},
          {"client", job.submitter},
          {"volume", job.volume},
          {"width", job.width},
          {"height", job.height},
          {"tiles_done", job.tiles_done},
          {"tiles_total", job.tiles_total},
          {"background_tiles", job.background_tiles},
          {"submitted_at", IsoTime(job.submitted)},
          {"started_at", when(job.started)},
          {"ended_at", when(job.ended)},
          {"seconds", job.seconds},
          {"frame_seconds", job.frame_seconds},
          {"workers", std::move(workers)},
          {"message", job.message}};
}

nlohmann::json ListJobs(const JobTable& jobs, bool ended, Clock::time_point now) {
  nlohmann::json j;
  j["jobs"] = nlohmann::json::array();
  for (const JobRecord& r : jobs.Records(ended, now)) j["jobs"].push_back(JobJson(r));
  return j;
}

nlohmann::json ListVolumes(const VolumeLibrary& library) {
  nlohmann::json j;
  j["volumes"] = nlohmann::json::array();
  for (const auto& v : library.volumes())
    j["volumes"].push_back({{"name", v.name}, {"sha256", v.sha256}, {"bytes", v.size}});
  return j;
}

}  // namespace zc::master
