// Reading and writing volume files. Every failure is a zc::Error that names the file and the
// offending field or value; no reader crashes or reads out of bounds on a malformed file.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "common/volume/volume.h"

namespace zc::volume {

// Raw input description (flags of `zerocast compress` for .raw files).
struct RawOptions {
  std::optional<std::array<int64_t, 3>> dims;
  std::optional<VoxelType> type;
  std::optional<std::array<double, 3>> spacing;
  bool big_endian = false;
  int channels = 1;  // 3: interleaved RGB (u8 only)
};

// Reads any supported input, chosen by path:
//   *.nii, *.nii.gz              NIfTI-1
//   *.nrrd, *.nhdr               NRRD (attached/detached, raw/gzip)
//   *.raw (and any other file)   raw with RawOptions, or a JSON sidecar PATH.json
//   directory of .dcm / DICOM    DICOM series (sorted by position, rescale → data units)
//   directory of .tif/.tiff/.png 2-D slice stack (natural sort, 8/16-bit, gray or RGB)
// `raw` describes raw files; its spacing also sets a slice stack's spacing (slices carry none);
// other formats ignore it. The result passes CheckConsistent and CheckFinite.
Volume ReadVolume(const std::string& path, const RawOptions& raw = {});

// Writes by extension: .raw (headerless little-endian, original type, x fastest),
// .nrrd (attached, raw encoding), .nii / .nii.gz (NIfTI-1).
void WriteVolume(const Volume& v, const std::string& path);

}  // namespace zc::volume
