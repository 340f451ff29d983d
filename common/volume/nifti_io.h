// NIfTI-1 and NIfTI-2 volumes (.nii, .nii.gz, and .hdr/.img pairs) and Analyze 7.5 (.hdr/.img),
// either byte order, through nifti_clib (libnifti2: its header reading, byte swapping, qform
// and sform matrices); this file checks every field it relies on and reads the voxels itself.
//
// Reading: datatypes uint8 (2), int16 (4), uint16 (512), float32 (16) and RGB24 (128) keep their
// type; int8 (256) becomes i16, int32 (8) / uint32 (768) become i16 or u16 when every value
// fits and f32 otherwise, float64 (64) becomes f32 (see samples.h); RGBA32 (2304) drops alpha.
// Other datatypes are refused. dim[0] may be 1..7; dimensions 4..7 count volumes, of which
// `volume_index` is read (a notice says how many there are). pixdim[1..3] gives the spacing
// (absolute value; 0, NaN or Inf is refused). scl_slope 0 or NaN means no rescale. The
// orientation (voxel index → RAS+ world, mm) comes from the sform when sform_code > 0, else
// from the qform when qform_code > 0, else (Analyze, or both codes 0) from pixdim alone, as
// nifti_clib defines it, with a notice that left and right are a guess. A sheared sform is
// refused.
//
// Writing: NIfTI-1 single file, vox_offset 352, little-endian, scl_slope/scl_inter from the
// rescale, pixdim from the spacing, sform (code 2, aligned) from the orientation if present.
// Dimensions must fit NIfTI-1's 16-bit fields (≤ 32767). A path ending in .gz is gzip-compressed.
#pragma once

#include <string>

#include "common/volume/volume.h"

namespace zc::volume {

Volume ReadNifti(const std::string& path, int64_t volume_index = 0);
void WriteNifti(const Volume& v, const std::string& path);

}  // namespace zc::volume
