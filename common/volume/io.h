// Reading and writing volume files. Every failure is a zc::Error that names the file and the
// offending field or value; no reader crashes or reads out of bounds on a malformed file.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "common/volume/volume.h"

namespace zc::volume {

// Input description: the raw flags of `zerocast compress` (dims, type, spacing, endianness,
// channels), and two that apply more widely: `orientation` (three letters such as RAS or LPS,
// orientation.h) places a raw file or a slice stack in patient space (formats that carry their
// own orientation refuse it), and `volume_index` picks one volume of a 4-D file (NIfTI dim[4],
// NRRD's or MetaImage's fourth axis); 3-D files accept only 0.
struct RawOptions {
  std::optional<std::array<int64_t, 3>> dims;
  std::optional<VoxelType> type;
  std::optional<std::array<double, 3>> spacing;
  bool big_endian = false;
  int channels = 1;  // 3: interleaved RGB (u8 only)
  std::optional<std::string> orientation;
  int64_t volume_index = 0;
};

// Reads any supported input, chosen by path:
//   *.nii, *.nii.gz, *.hdr/*.img NIfTI-1, NIfTI-2, Analyze 7.5 (nifti_io.h)
//   *.nrrd, *.nhdr               NRRD (attached/detached, raw/gzip)
//   *.mha, *.mhd                 MetaImage (attached/detached, raw/zlib)
//   *.raw, or any file with --dims/--type or a JSON sidecar PATH.json: raw with RawOptions
//   directory of .dcm / DICOM    DICOM series (sorted by position, rescale → data units)
//   directory of .tif/.tiff/.png 2-D slice stack (natural sort, 8/16-bit, gray or RGB)
// Any other file: "unknown volume format '.ext' (supported: ...)".
// `raw` describes raw files; its spacing also sets a slice stack's spacing (slices carry none);
// other formats ignore those fields. The result passes CheckConsistent and CheckFinite.
Volume ReadVolume(const std::string& path, const RawOptions& raw = {});

// Writes by extension: .raw (headerless little-endian, original type, x fastest),
// .nrrd (attached, raw encoding), .nii / .nii.gz (NIfTI-1).
// The formats ReadVolume reads, for messages.
const char* SupportedInputFormats();

void WriteVolume(const Volume& v, const std::string& path);

}  // namespace zc::volume
