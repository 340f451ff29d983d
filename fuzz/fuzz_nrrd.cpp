// NRRD headers and voxels (common/volume/nrrd_io.h), attached, through ReadVolume.
#include "fuzz/fuzz_volume_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  zc::fuzz::ReadVolumeFile("input.nrrd", data, size);
  return 0;
}
