// Zero-bit encoder: volume → block table, min–max octree and payload (format.h, block_record.h).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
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

// What a user asks of the reconstruction instead of a target: a PSNR (dB, over the data range;
// RGB per channel, over 255) and/or a largest error (data units; RGB per channel). 0: not asked.
struct QualityRequest {
  double min_psnr_db = 0;
  double max_error = 0;
  bool asked() const { return min_psnr_db > 0 || max_error > 0; }
};

// The smallest target (to within 2%) whose encoding meets the request, found with encodes at
// the targets a secant search on the measured error suggests (typically 3–6), starting from
// options.target; the file records the request (VolumeInfo::requested_*). 100% (lossless)
// meets any request for integer data; for f32 it is the best there is. Throws zc::Error, naming
// what lossless reaches, when nothing meets the request. `tried`, if given, receives the
// targets encoded, in order.
EncodedVolume EncodeForQuality(const volume::Volume& volume, const QualityRequest& request,
                               const EncodeOptions& options = {},
                               std::vector<double>* tried = nullptr);

}  // namespace zc::codec
