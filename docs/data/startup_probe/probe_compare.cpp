// The start-up probe before (one wall-clock render, the first thing the process does) and after
// (worker::MeasureRenderSpeed: thread CPU time, fastest of repeats after a warm-up), side by side.
// Built and run by run.sh.
#include <time.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include "common/render/ray_caster.h"
#include "common/render/volume_source.h"
#include "common/volume/volume.h"
#include "worker/hello.h"
using namespace zc;
double OldProbe() {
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
  const auto t0 = std::chrono::steady_clock::now();
  w.RenderTile({0, 0, 64, 64}, px.data());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s > 0 ? static_cast<double>(w.TakeCounters().samples) / s : 0.0;
}
int main(int argc, char** argv) {
  const bool old_first = argc > 1;
  double o = 0, n = 0;
  if (old_first) {
    o = OldProbe();
    n = worker::MeasureRenderSpeed();
  } else {
    n = worker::MeasureRenderSpeed();
    o = OldProbe();
  }
  std::printf("%.1f %.1f\n", o / 1e6, n / 1e6);
}
