// Procedural volumes for codec tests.
#pragma once

#include <cmath>
#include <cstring>
#include <functional>
#include <random>

#include "common/volume/volume.h"

namespace zc::test {

// Fills a volume of the given type from f(i, j, k, channel) (values cast to the type).
inline volume::Volume MakeVolume(std::array<int64_t, 3> dims, volume::VoxelType type,
                                 const std::function<double(int64_t, int64_t, int64_t, int)>& f,
                                 int channels = 1) {
  volume::Volume v;
  v.dims = dims;
  v.type = type;
  v.channels = channels;
  v.source = "procedural";
  v.data.resize(v.ByteSize());
  const size_t bytes = volume::VoxelTypeBytes(type);
  for (int64_t k = 0; k < dims[2]; ++k)
    for (int64_t j = 0; j < dims[1]; ++j)
      for (int64_t i = 0; i < dims[0]; ++i)
        for (int c = 0; c < channels; ++c) {
          const double x = f(i, j, k, c);
          uint8_t* p =
              v.data.data() + (static_cast<size_t>(v.Index(i, j, k)) * channels + c) * bytes;
          switch (type) {
            case volume::VoxelType::kU8:
              *p = static_cast<uint8_t>(x);
              break;
            case volume::VoxelType::kU16: {
              auto u = static_cast<uint16_t>(x);
              std::memcpy(p, &u, 2);
              break;
            }
            case volume::VoxelType::kI16: {
              auto s = static_cast<int16_t>(x);
              std::memcpy(p, &s, 2);
              break;
            }
            case volume::VoxelType::kF32: {
              auto fl = static_cast<float>(x);
              std::memcpy(p, &fl, 4);
              break;
            }
          }
        }
  return v;
}

// A smooth blob with edges and seeded noise, scaled to [0, peak].
inline volume::Volume Phantom(std::array<int64_t, 3> dims, volume::VoxelType type, double peak,
                              unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, peak * 0.01);
  return MakeVolume(dims, type, [&](int64_t i, int64_t j, int64_t k, int) {
    const double x = (double(i) + 0.5) / double(dims[0]) - 0.5,
                 y = (double(j) + 0.5) / double(dims[1]) - 0.5,
                 z = (double(k) + 0.5) / double(dims[2]) - 0.5;
    const double r = std::sqrt(x * x + y * y + z * z);
    double v = r < 0.35 ? 0.6 : 0.1;
    if (r < 0.15) v = 0.95;
    v += 0.05 * std::sin(20 * x) * std::cos(15 * y);
    v = std::clamp(v * peak + noise(rng), 0.0, peak);
    return std::round(v);
  });
}

}  // namespace zc::test
