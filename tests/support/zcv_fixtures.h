// Small real .zcv files for the tests of the parts that serve, cache or render volumes.
#pragma once

#include <array>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>

#include "common/codec/encoder.h"
#include "common/codec/zcv_file.h"
#include "tests/support/test_volumes.h"

namespace zc::test {

// Encodes the phantom (u16) at `target` into `path`; returns the path.
inline std::string WritePhantomZcv(const std::string& path,
                                   std::array<int64_t, 3> dims = {40, 36, 32}, double target = 0.07,
                                   unsigned seed = 7) {
  codec::EncodeOptions options;
  options.target = target;
  codec::WriteZcv(codec::Encode(Phantom(dims, volume::VoxelType::kU16, 4000, seed), options), path);
  return path;
}

inline std::string ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace zc::test
