// NIfTI-1/-2 and Analyze headers and voxels (common/volume/nifti_io.h) through ReadVolume.
// Inputs starting with the gzip magic are read as .nii.gz, the others as .nii.
#include "fuzz/fuzz_volume_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool gzip = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
  zc::fuzz::ReadVolumeFile(gzip ? "input.nii.gz" : "input.nii", data, size);
  return 0;
}
