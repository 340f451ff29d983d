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
nlohmann::json ListJobs(const JobTable& jobs);
nlohmann::json ListVolumes(const VolumeLibrary& library);

}  // namespace zc::master
