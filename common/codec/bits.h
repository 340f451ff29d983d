// Little-endian bit packing used by the .zcv payload. Fields are written LSB first; a reader
// fetches up to 57 bits at any bit offset with one unaligned 64-bit load, so every buffer it
// reads must be followed by at least 8 bytes of padding (the payload section guarantees it).
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <vector>

namespace zc::codec {

class BitWriter {
 public:
  void Put(uint64_t value, int width) {
    if (width == 0) return;
    value &= width == 64 ? ~0ull : ((1ull << width) - 1);
    acc_ |= value << fill_;
    if (fill_ + width >= 64) {
      Flush64();
      acc_ = fill_ == 0 ? 0 : value >> (64 - fill_);
      fill_ = fill_ + width - 64;
    } else {
      fill_ += width;
    }
    bits_ += static_cast<uint64_t>(width);
  }
  void PutSigned(int64_t value, int width) { Put(static_cast<uint64_t>(value), width); }
  uint64_t bit_count() const { return bits_; }
  // Pads to a whole byte and returns the bytes.
  std::vector<uint8_t> Finish() {
    for (int i = 0; i < fill_; i += 8) bytes_.push_back(static_cast<uint8_t>(acc_ >> i));
    acc_ = 0;
    fill_ = 0;
    return std::move(bytes_);
  }

 private:
  void Flush64() {
    for (int i = 0; i < 64; i += 8) bytes_.push_back(static_cast<uint8_t>(acc_ >> i));
  }
  std::vector<uint8_t> bytes_;
  uint64_t acc_ = 0;
  int fill_ = 0;
  uint64_t bits_ = 0;
};

// Reads `width` (0..57) bits at absolute bit offset `pos` of `base`.
inline uint64_t GetBits(const uint8_t* base, uint64_t pos, int width) {
  uint64_t word;
  std::memcpy(&word, base + (pos >> 3), 8);
  if constexpr (std::endian::native == std::endian::big) word = __builtin_bswap64(word);
  word >>= (pos & 7);
  return width == 0 ? 0 : word & ((1ull << width) - 1);
}

inline int32_t SignExtend(uint64_t raw, int width) {
  if (width == 0) return 0;
  const int shift = 64 - width;
  return static_cast<int32_t>(static_cast<int64_t>(raw << shift) >> shift);
}

// Bits needed to hold every value in [lo, hi] as an unsigned offset from lo.
inline int UnsignedWidth(uint64_t max_value) {
  return max_value == 0 ? 0 : 64 - std::countl_zero(max_value);
}
// Bits needed for a two's-complement code with magnitude up to max_abs.
inline int SignedWidth(int64_t max_abs) {
  return max_abs == 0 ? 0 : UnsignedWidth(static_cast<uint64_t>(max_abs)) + 1;
}

}  // namespace zc::codec
