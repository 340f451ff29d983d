// DICOM series through GDCM.
//
// A series directory holds one slice per file (*.dcm, or any file with the "DICM" preamble;
// DICOMDIR is ignored). Slices are sorted by ImagePositionPatient projected on the slice normal
// (from ImageOrientationPatient) and the z spacing is the mean distance between neighbours, not
// SliceThickness. Files without a position fall back to InstanceNumber order and
// SpacingBetweenSlices / SliceThickness. Pixels: PixelRepresentation 1 → i16 (8-bit signed is
// widened), unsigned ≤ 8 bits → u8, ≤ 16 bits → u16, 8-bit RGB → RGB u8; BitsStored below
// BitsAllocated is masked (and sign-extended). RescaleSlope/Intercept become the volume's
// rescale and must agree across slices. The orientation is index → RAS+ world (DICOM's LPS
// converted): columns along the rows, the columns and the step between the first and last
// sorted slice; a series whose slices step off the normal (gantry tilt: a sheared grid) is
// refused. Every slice must match the first in size, pixel format, orientation, pixel
// spacing and series; a mismatch names the file. A single (possibly multi-frame) file is read
// as a volume of its frames.
#pragma once

#include <string>

#include "common/volume/volume.h"

namespace zc::volume {

// True when `dir` contains a .dcm file or a file with the DICOM preamble ("DICM" at byte 128).
bool IsDicomDirectory(const std::string& dir);

// True for a .dcm name or a file with the DICOM preamble.
bool IsDicomFile(const std::string& path);

// `path` is a series directory or a single DICOM file.
Volume ReadDicomSeries(const std::string& path);

}  // namespace zc::volume
