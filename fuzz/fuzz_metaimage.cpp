// MetaImage headers and voxels (common/volume/metaimage_io.h), .mha with the data in the same
// file, through ReadVolume.
#include "fuzz/fuzz_volume_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  zc::fuzz::ReadVolumeFile("input.mha", data, size);
  return 0;
}
