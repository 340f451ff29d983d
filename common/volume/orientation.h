// Index → patient-world affines (docs/design.md §3): voxel (i, j, k) has its centre at
// p = A·(i, j, k)ᵀ + p₀ in RAS millimetres (+x the patient's right, +y anterior, +z superior).
//
// A Volume holds the affine row-major in a 4×4 (`orientation`, last row 0 0 0 1) with the
// reader's claim of where it came from (`orientation_source`). A volume without a claim renders
// as A = diag(spacing), p₀ = ½·spacing: its index axes are read as R, A, S.
// The spacing is the column lengths of A; a sheared A (columns not orthogonal) is refused.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace zc::volume {

using Affine = std::array<double, 16>;  // row-major 4×4, rows 0..2 = [A | p₀]

// Where a volume's affine came from (stored in .zcv headers: the values are part of the format).
enum class OrientationSource : uint8_t {
  kNone = 0,       // no claim: index × spacing
  kSform = 1,      // NIfTI sform (sform_code > 0)
  kQform = 2,      // NIfTI qform (qform_code > 0)
  kPixdim = 3,     // NIfTI / Analyze with neither: diag(pixdim), a guess
  kNrrdSpace = 4,  // NRRD space directions / space origin
  kDicom = 5,      // DICOM ImageOrientationPatient / ImagePositionPatient
  kMetaImage = 6,  // MetaImage TransformMatrix / Offset / AnatomicalOrientation
  kFlag = 7,       // --orientation on a raw file or slice stack
  kSidecar = 8,    // a raw file's JSON sidecar "orientation"
};
inline constexpr uint8_t kMaxOrientationSource = 8;

// "sform", "qform", "pixdim", "space directions", "DICOM IOP/IPP", "MetaImage TransformMatrix",
// "--orientation", "sidecar", "none".
const char* OrientationSourceName(OrientationSource source);

// diag(spacing), p₀ = ½·spacing: the frame of a volume without an orientation.
Affine IndexAffine(const std::array<double, 3>& spacing);

// The affine of a three-letter code ("RAS", "LPS", "ASR", ...: the direction each index axis
// points to, one of R/L, A/P, S/I each), columns scaled by `spacing`, p₀ = A·(½, ½, ½) so the
// box starts at the origin along the positive axes. Throws zc::Error naming `what` (a flag or
// field) for anything else.
Affine AffineFromLetters(const std::string& letters, const std::array<double, 3>& spacing,
                         const std::string& what);

// The three letters of the patient direction nearest to each index axis ("RAS" for identity,
// "LPS" for DICOM's default as RAS), as nifti_clib's nifti_dmat44_to_orientation chooses them
// (the permutation and signs whose rotation is closest to A's).
std::string OrientationLetters(const Affine& m);

// Column lengths of A (the spacing the affine implies).
std::array<double, 3> ColumnLengths(const Affine& m);

// What a usable affine's spacings and origin lie within (mm): nanometres to kilometres, no
// axis a million times coarser than another, the origin within a thousand kilometres.
inline constexpr double kMinSpacing = 1e-6, kMaxSpacing = 1e6, kMaxAnisotropy = 1e6,
                        kMaxOrigin = 1e9;

// Throws zc::Error naming `where` when the affine is unusable: a non-finite entry, a zero
// column, a last row other than 0 0 0 1, spacings or an origin outside the bounds above, or
// columns that are not orthogonal (|cos| > 1e-3 between two of them: a sheared grid, such as
// a CT with gantry tilt).
void CheckAffine(const Affine& m, const std::string& where);

// Converts an affine in LPS world coordinates (DICOM, NRRD's left-posterior-superior, ITK /
// MetaImage) to RAS: x and y rows negated.
Affine LpsToRas(const Affine& lps);

// "1 0 0 -90; 0 1 0 -126; 0 0 1 -72": rows of [A | p₀], for messages and image metadata.
std::string FormatAffine(const Affine& m);

}  // namespace zc::volume
