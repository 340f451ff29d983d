// NRRD volumes: attached (.nrrd) or detached (.nhdr + data file relative to the header's
// folder), encodings raw and gzip, either byte order.
//
// Types: uchar/ushort/short/float and their aliases (uint8, unsigned short, int16, ...) keep
// their type; signed char, int, unsigned int and double are converted as samples.h describes.
// Dimension 3 (2 reads as one slice; 4 with a first axis of size 3 is RGB u8, any other 4-D
// file counts volumes along its last axis, of which `volume_index` is read). The spacing
// comes from "space directions" (length of each vector) or else "spacings" (nan = unknown = 1).
// "byte skip" (-1 for raw encoding: data at the end of the file) and "line skip" are honoured;
// a missing "endian" field means little-endian. With space directions and a 3-D space, the
// orientation is index → RAS+ world (left-posterior-superior and scanner-xyz, DICOM's LPS,
// and left-anterior-superior are converted; another space is taken as RAS with a notice; a
// sheared set of directions is refused). The rescale is kept
// in key/value pairs "rescale_slope:=" and "rescale_intercept:=" (NRRD has no standard field).
//
// Writing: attached, raw encoding, little-endian; spacings, or space directions + origin in
// right-anterior-superior space when the volume has an orientation.
#pragma once

#include <string>

#include "common/volume/volume.h"

namespace zc::volume {

Volume ReadNrrd(const std::string& path, int64_t volume_index = 0);
void WriteNrrd(const Volume& v, const std::string& path);

}  // namespace zc::volume
