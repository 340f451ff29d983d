// Zero-bit encoder: volume → block table, min–max octree and payload (format.h, block_record.h).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "common/codec/format.h"
#include "common/volume/volume.h"

namespace zc::codec {

struct EncodeOptions {
  // Fraction of detail coefficients to keep, 0..1. Exactly 1 means lossless.
  double target = 0.07;
  // Quantization step of surviving details in units of the threshold (orthonormal scale).
  double quant_factor = 1.0;
  int threads = 0;  // 0 = hardware threads
  // Called with the fraction done (0..1) from the encoding threads; may be empty.
  std::function<void(double)> progress;
};

// The encoder's output: header fields and the three sections, ready to write or to view.
struct EncodedVolume {
  VolumeInfo info;
  std::vector<uint8_t> block_table;
  std::vector<uint8_t> octree;
  std::vector<uint8_t> payload;  // ends with 8 bytes of zero padding
};

// Encodes `volume` (any voxel type, 1 or 3 channels). Throws zc::Error on unsupported input
// (NaN/Inf, empty volume) naming the volume's source.
EncodedVolume Encode(const volume::Volume& volume, const EncodeOptions& options = {});

}  // namespace zc::codec
