// How a worker introduces itself to the master (docs/design.md §6): host, cores, threads, build, a
// quick measured speed, its cell server and the volumes it has cached.
#pragma once

#include <string>
#include <vector>

#include "common/net/address.h"
#include "proto/zerocast.pb.h"

namespace zc::worker {

std::string HostName();

// Samples per second of one render thread: one thread renders a small procedural volume
// (about 50 ms).
double MeasureRenderSpeed();

// The hello (its protocol version, role and name are the handshake's to fill in).
// `cell_server` has port 0 when the worker serves no part.
proto::Hello WorkerHello(int threads, double measured_speed, const net::HostPort& cell_server,
                         const std::vector<std::string>& cached_volumes);

}  // namespace zc::worker
