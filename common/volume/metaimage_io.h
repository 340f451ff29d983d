// MetaImage volumes (ITK's MetaIO): .mha (header and data in one file) and .mhd (header, data in
// the file ElementDataFile names, relative to the header's folder), raw or zlib-compressed
// (CompressedData = True), either byte order.
//
// Header keys (one "Key = value" per line, ElementDataFile last): NDims 2..4, DimSize,
// ElementType (MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_UINT, MET_INT, MET_FLOAT,
// MET_DOUBLE; converted as samples.h says), ElementNumberOfChannels (1, or 3 with MET_UCHAR:
// RGB), ElementSpacing, ElementByteOrderMSB / BinaryDataByteOrderMSB, HeaderSize (−1: the data
// ends the file), CompressedData, CompressedDataSize, ElementDataFile (LOCAL or one file name).
// A fourth dimension counts volumes, of which `volume_index` is read.
//
// Orientation. MetaImage's world is LPS (ITK's convention). The index → LPS affine has column i
// = ElementSpacing[i] · (TransformMatrix[3i], TransformMatrix[3i+1], TransformMatrix[3i+2]) (ITK
// writes the direction of index axis i there; Rotation and Orientation are synonyms) and origin
// Offset (synonyms Origin, Position); it is converted to RAS. Without a TransformMatrix,
// AnatomicalOrientation (ITK's three letters naming where each index axis comes from: "RAI" for
// ITK's identity direction) gives the directions. A header with none of these keys makes no
// claim: index × spacing. A sheared matrix is refused.
#pragma once

#include <cstdint>
#include <string>

#include "common/volume/volume.h"

namespace zc::volume {

Volume ReadMetaImage(const std::string& path, int64_t volume_index = 0);

}  // namespace zc::volume
