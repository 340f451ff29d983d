// The 8-bit quantization of every 8-bit output: image files, and the pixels a worker sends for
// them (so a farm frame written to PNG is the local render's PNG, byte for byte).
#pragma once

#include <cstdint>

namespace zc {

// round(clamp(x, 0, 1) · 255), NaN → 0.
inline uint8_t QuantizeToByte(float x) {
  if (!(x > 0.f)) return 0;  // also NaN
  const float c = x > 1.f ? 1.f : x;
  return static_cast<uint8_t>(c * 255.f + 0.5f);
}

}  // namespace zc
