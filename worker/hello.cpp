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

struct SpeedProbe::Parts {
  Parts() {
    volume.dims = {32, 32, 32};
    volume.type = volume::VoxelType::kU8;
    volume.data.resize(volume.ByteSize());
    for (int64_t i = 0; i < volume.VoxelCount(); ++i)
      volume.data[static_cast<size_t>(i)] = static_cast<uint8_t>((i * 37) % 251);
    source = std::make_unique<render::DenseSource>(volume);
    render::RenderRequest req;
    req.width = req.height = 64;
    req.ert = 1.0;
    req.tf = render::TransferFunction({{0, 1, 1, 1, 0}, {250, 1, 1, 1, 0.01}}, {});
    scene = std::make_unique<render::Scene>(*source, req);
    worker = std::make_unique<render::TileWorker>(*scene);
  }
  volume::Volume volume;
  std::unique_ptr<render::DenseSource> source;
  std::unique_ptr<render::Scene> scene;
  std::unique_ptr<render::TileWorker> worker;
  std::vector<float> pixels = std::vector<float>(64 * 64 * 3);
};

SpeedProbe::SpeedProbe() : parts_(std::make_unique<Parts>()) {}
SpeedProbe::~SpeedProbe() = default;

uint64_t SpeedProbe::RenderOnce() {
  parts_->worker->RenderTile({0, 0, 64, 64}, parts_->pixels.data());
  return parts_->worker->TakeCounters().samples;
}

double MeasureRenderSpeed() {
  SpeedProbe probe;
  // One render is a few milliseconds: a single wall-clock timing measures page faults, cold
  // caches and whatever else the host runs at that moment. The thread's CPU time is what a
  // render costs however the host shares its cores; after a warm-up, the fastest of repeated
  // renders within a short budget is the speed.
  const auto cpu_seconds = [] {
    timespec t{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  };
  const uint64_t samples = probe.RenderOnce();
  const auto budget_end = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
  double best = 0;
  for (int run = 0; run < 5 || (std::chrono::steady_clock::now() < budget_end && run < 200);
       ++run) {
    const double t0 = cpu_seconds();
    probe.RenderOnce();
    const double s = cpu_seconds() - t0;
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
