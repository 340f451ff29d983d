// How a worker introduces itself to the master (docs/design.md §6): host, cores, threads, build, a
// quick measured speed, its cell server and the volumes it has cached.
#pragma once

#include <cstdint>
#include <memory>

#include <string>
#include <vector>

#include "common/net/address.h"
#include "proto/zerocast.pb.h"

namespace zc::worker {

std::string HostName();

// The start-up probe's frame: one 64×64 tile of a fixed 32³ procedural volume, the same on
// every worker, so their speeds compare.
class SpeedProbe {
 public:
  SpeedProbe();
  ~SpeedProbe();
  // Renders the tile once on the calling thread; returns the samples it took.
  uint64_t RenderOnce();

 private:
  struct Parts;
  std::unique_ptr<Parts> parts_;
};

// Samples per second of one render thread: SpeedProbe's tile, a warm-up and then the fastest of
// repeated renders by the thread's CPU time (about 0.2 s).
double MeasureRenderSpeed();

// The hello (its protocol version, role and name are the handshake's to fill in).
// `cell_server` has port 0 when the worker serves no part.
proto::Hello WorkerHello(int threads, double measured_speed, const net::HostPort& cell_server,
                         const std::vector<std::string>& cached_volumes);

}  // namespace zc::worker
