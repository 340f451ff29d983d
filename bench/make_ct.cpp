#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <vector>

#include "bench/bench_commands.h"
#include "common/util/check.h"
#include "common/util/progress.h"

namespace zc::bench {

int RunMakeCt(const MakeCtArgs& a) {
  const volume::Volume src = volume::ReadVolume(a.input);
  if (src.channels != 1) throw Error(a.input + ": scalar volume expected");
  const auto& n = src.dims;
  const auto& m = a.dims;
  std::FILE* f = std::fopen(a.output.c_str(), "wb");
  if (!f) throw Error("cannot create '" + a.output + "'");
  std::mt19937_64 rng(a.seed);
  std::normal_distribution<double> noise(0.0, a.sigma);
  std::vector<uint16_t> slice(static_cast<size_t>(m[0] * m[1]));
  ProgressBar bar("make-ct", m[2]);
  // Voxel centers map onto voxel centers: q = (i + 0.5) * n / m - 0.5, clamped.
  auto coord = [](int64_t i, int64_t from, int64_t to, int64_t* i0, double* w) {
    const double q = std::clamp(
        (static_cast<double>(i) + 0.5) * static_cast<double>(from) / static_cast<double>(to) - 0.5,
        0.0, static_cast<double>(from - 1));
    *i0 = std::min<int64_t>(static_cast<int64_t>(q), from - 2 < 0 ? 0 : from - 2);
    *w = from == 1 ? 0.0 : q - static_cast<double>(*i0);
  };
  std::vector<int64_t> xi(m[0]), yi(m[1]);
  std::vector<double> xw(m[0]), yw(m[1]);
  for (int64_t i = 0; i < m[0]; ++i) coord(i, n[0], m[0], &xi[i], &xw[i]);
  for (int64_t j = 0; j < m[1]; ++j) coord(j, n[1], m[1], &yi[j], &yw[j]);
  auto at = [&](int64_t i, int64_t j, int64_t k) {
    return src.StoredValue(
        src.Index(std::min(i, n[0] - 1), std::min(j, n[1] - 1), std::min(k, n[2] - 1)));
  };
  for (int64_t k = 0; k < m[2]; ++k) {
    int64_t k0;
    double wz;
    coord(k, n[2], m[2], &k0, &wz);
    for (int64_t j = 0; j < m[1]; ++j)
      for (int64_t i = 0; i < m[0]; ++i) {
        const int64_t i0 = xi[i], j0 = yi[j];
        const double wx = xw[i], wy = yw[j];
        double v = 0;
        for (int dz = 0; dz < 2; ++dz)
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx)
              v += (dx ? wx : 1 - wx) * (dy ? wy : 1 - wy) * (dz ? wz : 1 - wz) *
                   at(i0 + dx, j0 + dy, k0 + dz);
        v = std::clamp(std::round(v * a.scale + noise(rng)), 0.0, a.clip);
        slice[static_cast<size_t>(i + m[0] * j)] = static_cast<uint16_t>(v);
      }
    if (std::fwrite(slice.data(), 2, slice.size(), f) != slice.size()) {
      std::fclose(f);
      throw Error("write error on '" + a.output + "'");
    }
    bar.Advance();
  }
  std::fclose(f);
  bar.Finish();
  std::ofstream(a.output + ".json")
      << "{\"dims\": [" << m[0] << ", " << m[1] << ", " << m[2]
      << "], \"type\": \"u16\", \"spacing\": [" << src.spacing[0] * double(n[0]) / double(m[0])
      << ", " << src.spacing[1] * double(n[1]) / double(m[1]) << ", "
      << src.spacing[2] * double(n[2]) / double(m[2]) << "], \"endian\": \"little\"}\n";
  std::printf("%s: %lldx%lldx%lld u16, synthetic CT-like volume derived from real MRI %s\n",
              a.output.c_str(), static_cast<long long>(m[0]), static_cast<long long>(m[1]),
              static_cast<long long>(m[2]), a.input.c_str());
  return 0;
}

}  // namespace zc::bench
