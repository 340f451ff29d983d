// Volumes and files for the tests of every library, in one place: volumes made from a function
// of the voxel position, the phantom (a ball with edges and seeded noise), a fixed pattern for
// every voxel type and channel count, and files written, read and gzipped.
//
// The volume library's tests name these from zc::volume::testing (below), the others from
// zc::test.
#pragma once

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "common/util/check.h"
#include "common/volume/volume.h"
#include "tests/support/scratch.h"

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

inline void WriteBytes(const std::string& path, const void* data, size_t size) {
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  ASSERT_TRUE(out.good()) << path;
}
inline void WriteBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  WriteBytes(path, bytes.data(), bytes.size());
}
inline void WriteText(const std::string& path, const std::string& text) {
  WriteBytes(path, text.data(), text.size());
}
inline std::vector<uint8_t> ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::vector<uint8_t> Gzip(const std::vector<uint8_t>& in) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::vector<uint8_t> out(deflateBound(&zs, static_cast<uLong>(in.size())) + 64);
  zs.next_in = const_cast<Bytef*>(in.data());
  zs.avail_in = static_cast<uInt>(in.size());
  zs.next_out = out.data();
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

// A volume whose voxels follow a fixed pattern covering each type's interesting values
// (negative i16, fractional f32, the full u8/u16 range).
inline volume::Volume MakeVolume(volume::VoxelType type, int channels = 1,
                                 std::array<int64_t, 3> dims = {5, 4, 3}) {
  volume::Volume v;
  v.dims = dims;
  v.type = type;
  v.channels = channels;
  v.spacing = {0.5, 1.25, 2.0};
  v.source = "synthetic";
  v.data.resize(v.ByteSize());
  const size_t n = static_cast<size_t>(v.VoxelCount()) * static_cast<size_t>(channels);
  for (size_t i = 0; i < n; ++i) {
    const auto k = static_cast<int64_t>(i);
    switch (type) {
      case volume::VoxelType::kU8:
        v.data[i] = static_cast<uint8_t>((k * 37 + 11) % 256);
        break;
      case volume::VoxelType::kU16: {
        const auto x = static_cast<uint16_t>((k * 4099 + 7) % 65536);
        std::memcpy(&v.data[2 * i], &x, 2);
        break;
      }
      case volume::VoxelType::kI16: {
        const auto x = static_cast<int16_t>((k * 3001) % 65536 - 32768);
        std::memcpy(&v.data[2 * i], &x, 2);
        break;
      }
      case volume::VoxelType::kF32: {
        const float x = static_cast<float>(k) * 0.37f - 11.5f;
        std::memcpy(&v.data[4 * i], &x, 4);
        break;
      }
    }
  }
  return v;
}

inline void ExpectSameVoxels(const volume::Volume& a, const volume::Volume& b) {
  EXPECT_EQ(a.dims, b.dims);
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.channels, b.channels);
  EXPECT_TRUE(a.data == b.data) << "voxel data differs";
}

inline void ExpectSameGeometry(const volume::Volume& a, const volume::Volume& b,
                               double tol = 1e-6) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a.spacing[i], b.spacing[i], tol) << "axis " << i;
}

// The voxel types with the channel counts a Volume allows: u8, u16, i16, f32 and RGB u8.
struct Layout {
  volume::VoxelType type;
  int channels;
  const char* name;
};
inline const std::vector<Layout>& AllLayouts() {
  static const std::vector<Layout> kLayouts = {{volume::VoxelType::kU8, 1, "u8"},
                                               {volume::VoxelType::kU16, 1, "u16"},
                                               {volume::VoxelType::kI16, 1, "i16"},
                                               {volume::VoxelType::kF32, 1, "f32"},
                                               {volume::VoxelType::kU8, 3, "rgb"}};
  return kLayouts;
}

// The native-order samples in big-endian order.
inline std::vector<uint8_t> BigEndian(std::vector<uint8_t> bytes, size_t width) {
  if (std::endian::native == std::endian::big) return bytes;
  for (size_t i = 0; i + width <= bytes.size(); i += width)
    std::reverse(bytes.begin() + static_cast<std::ptrdiff_t>(i),
                 bytes.begin() + static_cast<std::ptrdiff_t>(i + width));
  return bytes;
}

}  // namespace zc::test

namespace zc::volume::testing {

namespace fs = std::filesystem;
using namespace zc::test;  // the names the volume library's tests use

}  // namespace zc::volume::testing
