// The JSON sidecar of a raw volume (common/volume/raw_io.h): the input is the sidecar, beside a
// fixed 64-byte data file (4×4×4 u8, 2×4×4 u16, ...), read through ReadVolume.
#include <array>

#include "fuzz/fuzz_volume_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string raw_path = [] {
    std::array<uint8_t, 64> voxels{};
    for (size_t i = 0; i < voxels.size(); ++i) voxels[i] = static_cast<uint8_t>(i * 37);
    return zc::fuzz::WriteScratchFile("input.raw", voxels.data(), voxels.size());
  }();
  zc::fuzz::WriteScratchFile("input.raw.json", data, size);
  try {
    const zc::volume::Volume v = zc::volume::ReadVolume(raw_path);
    zc::volume::CheckConsistent(v);
  } catch (const zc::Error&) {
  }
  return 0;
}
