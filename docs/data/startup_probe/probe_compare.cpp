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
// The old probe: one wall-clock render of the same tile, the first thing the process does.
double OldProbe() {
  worker::SpeedProbe probe;
  const auto t0 = std::chrono::steady_clock::now();
  const uint64_t samples = probe.RenderOnce();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s > 0 ? static_cast<double>(samples) / s : 0.0;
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
