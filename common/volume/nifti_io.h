// NIfTI-1 single-file volumes (.nii, .nii.gz; either byte order).
//
// Reading: datatypes uint8 (2), int16 (4), uint16 (512), float32 (16) and RGB24 (128) keep their
// type; int8 (256) becomes i16, int32 (8) / uint32 (768) become i16 or u16 when every value
// fits and f32 otherwise, float64 (64) becomes f32 (see samples.h); RGBA32 (2304) drops alpha.
// Other datatypes are refused. dim[0] may be 1..7 as long as dimensions beyond the third are 1.
// pixdim[1..3] gives the spacing (absolute value; 0, NaN or Inf is refused). scl_slope 0 or NaN
// means no rescale. The orientation comes from the sform when sform_code > 0, else from the
// qform when qform_code > 0 (voxel index → RAS+ world, mm).
//
// Writing: NIfTI-1 single file, vox_offset 352, little-endian, scl_slope/scl_inter from the
// rescale, pixdim from the spacing, sform (code 2, aligned) from the orientation if present.
// Dimensions must fit NIfTI-1's 16-bit fields (≤ 32767). A path ending in .gz is gzip-compressed.
#pragma once

#include <string>

#include "common/volume/volume.h"

namespace zc::volume {

Volume ReadNifti(const std::string& path);
void WriteNifti(const Volume& v, const std::string& path);

}  // namespace zc::volume
