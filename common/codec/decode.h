// Whole-volume reconstruction (for `decompress`, `inspect --against` and benchmarks).
#pragma once

#include <array>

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

// How much larger steps are across 4³ cell faces than inside cells, per axis: the mean of
// |d[i + 1] − d[i]| over neighbour pairs of `decoded` straddling a cell face (i mod 4 = 3)
// divided by the mean over the pairs inside cells, both over the pairs whose first voxel's
// original value (data units; RGB: luma) is above `threshold` (e.g. the `auto` preset's Otsu
// threshold, which leaves out the background). The original's own is about 1; plain Haar at
// 7% leaves steps (1.7–2.0 on the Colin27 head). NaN on an axis with no such pairs.
std::array<double, 3> FaceRatio(const volume::Volume& original, const volume::Volume& decoded,
                                double threshold);

}  // namespace zc::codec
