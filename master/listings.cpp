#include "master/listings.h"

#include "common/net/address.h"

namespace zc::master {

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

nlohmann::json ListJobs(const JobTable& jobs) {
  nlohmann::json j;
  j["jobs"] = nlohmann::json::array();
  for (const auto& job : jobs.jobs())
    j["jobs"].push_back({{"id", job->id},
                         {"volume", job->volume.name},
                         {"tiles_done", job->tiles_done},
                         {"tiles_total", job->tiles.size()},
                         {"client", job->client ? job->client->name : ""}});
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
