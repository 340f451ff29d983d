// Stored samples as files hold them, and their conversion into a Volume's voxel types.
//
// Files may hold types a Volume does not (int8, int32, uint32, float64). They are converted
// exactly where possible: int8 → i16; int32/uint32 → i16 or u16 when every value fits, else f32
// (exact up to |v| = 2^24, rounded beyond); float64 → f32 (rounded; values beyond the float
// range are refused).
#pragma once

#include <bit>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/volume/byte_stream.h"
#include "common/volume/volume.h"

namespace zc::volume {

enum class SampleType { kU8, kI8, kU16, kI16, kU32, kI32, kF32, kF64 };

inline constexpr bool kHostBigEndian = std::endian::native == std::endian::big;

size_t SampleBytes(SampleType t);
const char* SampleTypeName(SampleType t);
SampleType SampleTypeOf(VoxelType t);

// Reverses the byte order of every `width`-byte element.
void SwapBytesInPlace(std::span<uint8_t> data, size_t width);

// Sets v.type and v.data from file samples (`bytes` in the file's byte order). v.channels must
// be set; RGB (3 channels) needs u8 samples. Errors name v.source.
void StoreSamples(std::vector<uint8_t> bytes, SampleType type, bool big_endian, Volume& v);

// Writes the volume's voxels little-endian, x fastest, in their own type.
void WriteSamplesLittleEndian(const Volume& v, ByteSink& out);

}  // namespace zc::volume
