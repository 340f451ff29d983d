// Helpers shared by the volume tests: scratch directories, synthetic volumes, file writing.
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
#include <random>
#include <string>
#include <vector>

#include "common/util/check.h"
#include "common/volume/volume.h"
#include "tests/scratch.h"

namespace zc::volume::testing {

namespace fs = std::filesystem;

using zc::test::Cat;
using zc::test::ErrorOf;
using zc::test::ScratchDir;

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
inline Volume MakeVolume(VoxelType type, int channels = 1,
                         std::array<int64_t, 3> dims = {5, 4, 3}) {
  Volume v;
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
      case VoxelType::kU8:
        v.data[i] = static_cast<uint8_t>((k * 37 + 11) % 256);
        break;
      case VoxelType::kU16: {
        const auto x = static_cast<uint16_t>((k * 4099 + 7) % 65536);
        std::memcpy(&v.data[2 * i], &x, 2);
        break;
      }
      case VoxelType::kI16: {
        const auto x = static_cast<int16_t>((k * 3001) % 65536 - 32768);
        std::memcpy(&v.data[2 * i], &x, 2);
        break;
      }
      case VoxelType::kF32: {
        const float x = static_cast<float>(k) * 0.37f - 11.5f;
        std::memcpy(&v.data[4 * i], &x, 4);
        break;
      }
    }
  }
  return v;
}

inline void ExpectSameVoxels(const Volume& a, const Volume& b) {
  EXPECT_EQ(a.dims, b.dims);
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.channels, b.channels);
  EXPECT_TRUE(a.data == b.data) << "voxel data differs";
}

inline void ExpectSameGeometry(const Volume& a, const Volume& b, double tol = 1e-6) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a.spacing[i], b.spacing[i], tol) << "axis " << i;
}

// The voxel types with the channel counts a Volume allows: u8, u16, i16, f32 and RGB u8.
struct Layout {
  VoxelType type;
  int channels;
  const char* name;
};
inline const std::vector<Layout>& AllLayouts() {
  static const std::vector<Layout> kLayouts = {{VoxelType::kU8, 1, "u8"},
                                               {VoxelType::kU16, 1, "u16"},
                                               {VoxelType::kI16, 1, "i16"},
                                               {VoxelType::kF32, 1, "f32"},
                                               {VoxelType::kU8, 3, "rgb"}};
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

}  // namespace zc::volume::testing
