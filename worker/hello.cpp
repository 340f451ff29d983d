#include "worker/hello.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>

#include "common/render/ray_caster.h"
#include "common/render/volume_source.h"
#include "common/util/parallel.h"
#include "common/volume/volume.h"

namespace zc::worker {

std::string HostName() {
  char name[256] = {};
  ::gethostname(name, sizeof name - 1);
  return name;
}

double MeasureRenderSpeed() {
  volume::Volume v;
  v.dims = {32, 32, 32};
  v.type = volume::VoxelType::kU8;
  v.data.resize(v.ByteSize());
  for (int64_t i = 0; i < v.VoxelCount(); ++i)
    v.data[static_cast<size_t>(i)] = static_cast<uint8_t>((i * 37) % 251);
  const render::DenseSource source(v);
  render::RenderRequest req;
  req.width = req.height = 64;
  req.ert = 1.0;
  req.tf = render::TransferFunction({{0, 1, 1, 1, 0}, {250, 1, 1, 1, 0.01}}, {});
  const render::Scene scene(source, req);
  render::TileWorker w(scene);
  std::vector<float> px(64 * 64 * 3);
  // One render is a few milliseconds: a single wall-clock timing measures page faults, cold
  // caches and whatever else the host runs at that moment. The thread's CPU time is what a
  // render costs however the host shares its cores; after a warm-up, the fastest of repeated
  // renders within a short budget is the speed.
  const auto cpu_seconds = [] {
    timespec t{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  };
  w.RenderTile({0, 0, 64, 64}, px.data());
  const uint64_t samples = w.TakeCounters().samples;
  const auto budget_end = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
  double best = 0;
  for (int run = 0; run < 5 || (std::chrono::steady_clock::now() < budget_end && run < 200);
       ++run) {
    const double t0 = cpu_seconds();
    w.RenderTile({0, 0, 64, 64}, px.data());
    const double s = cpu_seconds() - t0;
    w.TakeCounters();
    if (s > 0) best = std::max(best, static_cast<double>(samples) / s);
  }
  return best;
}

proto::Hello WorkerHello(int threads, double measured_speed, const net::HostPort& cell_server,
                         const std::vector<std::string>& cached_volumes) {
  proto::Hello hello;
  hello.set_host(HostName());
  hello.set_cores(static_cast<uint32_t>(HardwareThreads()));
  hello.set_threads(static_cast<uint32_t>(threads));
  hello.set_build(std::string("zerocast ") + ZC_VERSION);
  hello.set_measured_speed(measured_speed);
  if (cell_server.port != 0) {
    hello.set_peer_host(cell_server.host);
    hello.set_peer_port(cell_server.port);
  }
  for (const auto& sha : cached_volumes) hello.add_cached_volumes(sha);
  return hello;
}

}  // namespace zc::worker
