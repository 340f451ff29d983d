// Whole-volume reconstruction (for `decompress`, `inspect --against` and benchmarks).
#pragma once

#include "common/codec/compressed_volume.h"
#include "common/volume/volume.h"

namespace zc::codec {

// Decodes every voxel back to the original voxel type (f32 through the fixed-point mapping,
// RGB through YCoCg-R), carrying spacing, rescale and orientation.
volume::Volume DecodeToVolume(const CompressedVolume& compressed, int threads = 0);

// Error of `decoded` against `original` in data units (RGB: per channel). Throws zc::Error if
// their dimensions or channel counts differ.
struct ErrorStats {
  double rmse = 0.0, psnr_db = 0.0, peak = 0.0, max_abs_error = 0.0;
  bool exact = false;  // every voxel identical in data units
};
ErrorStats CompareVolumes(const volume::Volume& original, const volume::Volume& decoded);

}  // namespace zc::codec
