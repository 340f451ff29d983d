// What `zerocast workers|jobs|volumes --json` print (docs/design.md §8): the master's state as
// JSON. The keys are relied on outside the project: add, never rename.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>

#include "common/farm/tile_scheduler.h"
#include "master/job_table.h"
#include "master/peer_registry.h"
#include "master/volume_library.h"

namespace zc::master {

// The master's own counters, for `workers --json` → "master".
struct MasterCounters {
  int io_threads = 1;
  uint64_t messages_handled = 0;  // on the scheduling strand
  double serial_seconds = 0;      // time that strand spent in handlers and dispatches
};

nlohmann::json ListWorkers(const PeerRegistry& peers, const farm::TileScheduler& scheduler,
                           const MasterCounters& counters, Clock::time_point now);
// One job as every JSON view shows it (`zerocast jobs --json`, `job ID --json`, the HTTP API):
// id, state, client (its submitter), volume, width, height, tiles_done, tiles_total,
// background_tiles, submitted_at, started_at, ended_at (ISO 8601 UTC, null until then),
// seconds, frame_seconds, workers [{name, tiles}], message.
nlohmann::json JobJson(const JobRecord& job);
// {"jobs": [...]}: the active jobs, and with `ended` the history after them, newest first.
nlohmann::json ListJobs(const JobTable& jobs, bool ended = false,
                        Clock::time_point now = Clock::now());
// "2026-12-21T20:41:07.250Z".
std::string IsoTime(WallClock::time_point t);
nlohmann::json ListVolumes(const VolumeLibrary& library);

}  // namespace zc::master
