#include "common/volume/samples.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/util/check.h"

namespace zc::volume {
namespace {

template <typename T>
T Load(const uint8_t* p) {
  T x;
  std::memcpy(&x, p, sizeof(T));
  return x;
}

template <typename T>
void Store(uint8_t* p, T x) {
  std::memcpy(p, &x, sizeof(T));
}

template <typename From, typename To>
std::vector<uint8_t> Convert(const std::vector<uint8_t>& in) {
  const size_t n = in.size() / sizeof(From);
  std::vector<uint8_t> out(n * sizeof(To));
  for (size_t i = 0; i < n; ++i)
    Store<To>(&out[i * sizeof(To)], static_cast<To>(Load<From>(&in[i * sizeof(From)])));
  return out;
}

// 32-bit integers: exact 16-bit storage when the values allow it, else float.
template <typename T>
void StoreInt32(const std::vector<uint8_t>& bytes, Volume& v) {
  const size_t n = bytes.size() / sizeof(T);
  T lo = std::numeric_limits<T>::max(), hi = std::numeric_limits<T>::lowest();
  for (size_t i = 0; i < n; ++i) {
    const T x = Load<T>(&bytes[i * sizeof(T)]);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  const int64_t lo64 = static_cast<int64_t>(lo), hi64 = static_cast<int64_t>(hi);
  if (n == 0 || (lo64 >= 0 && hi64 <= 65535)) {
    v.type = VoxelType::kU16;
    v.data = Convert<T, uint16_t>(bytes);
  } else if (lo64 >= -32768 && hi64 <= 32767) {
    v.type = VoxelType::kI16;
    v.data = Convert<T, int16_t>(bytes);
  } else {
    v.type = VoxelType::kF32;
    v.data = Convert<T, float>(bytes);
  }
}

}  // namespace

size_t SampleBytes(SampleType t) {
  switch (t) {
    case SampleType::kU8:
    case SampleType::kI8:
      return 1;
    case SampleType::kU16:
    case SampleType::kI16:
      return 2;
    case SampleType::kU32:
    case SampleType::kI32:
    case SampleType::kF32:
      return 4;
    case SampleType::kF64:
      return 8;
  }
  return 1;
}

const char* SampleTypeName(SampleType t) {
  switch (t) {
    case SampleType::kU8:
      return "uint8";
    case SampleType::kI8:
      return "int8";
    case SampleType::kU16:
      return "uint16";
    case SampleType::kI16:
      return "int16";
    case SampleType::kU32:
      return "uint32";
    case SampleType::kI32:
      return "int32";
    case SampleType::kF32:
      return "float32";
    case SampleType::kF64:
      return "float64";
  }
  return "?";
}

SampleType SampleTypeOf(VoxelType t) {
  switch (t) {
    case VoxelType::kU8:
      return SampleType::kU8;
    case VoxelType::kU16:
      return SampleType::kU16;
    case VoxelType::kI16:
      return SampleType::kI16;
    case VoxelType::kF32:
      return SampleType::kF32;
  }
  return SampleType::kU8;
}

void SwapBytesInPlace(std::span<uint8_t> data, size_t width) {
  if (width <= 1) return;
  for (size_t i = 0; i + width <= data.size(); i += width) std::reverse(&data[i], &data[i + width]);
}

void StoreSamples(std::vector<uint8_t> bytes, SampleType type, bool big_endian, Volume& v) {
  const size_t width = SampleBytes(type);
  ZC_CHECK(bytes.size() % width == 0);
  if (v.channels == 3 && type != SampleType::kU8)
    throw Error("'" + v.source + "': RGB volumes must have 8-bit unsigned samples, not " +
                SampleTypeName(type));
  if (big_endian != kHostBigEndian) SwapBytesInPlace(bytes, width);
  switch (type) {
    case SampleType::kU8:
      v.type = VoxelType::kU8;
      v.data = std::move(bytes);
      return;
    case SampleType::kU16:
      v.type = VoxelType::kU16;
      v.data = std::move(bytes);
      return;
    case SampleType::kI16:
      v.type = VoxelType::kI16;
      v.data = std::move(bytes);
      return;
    case SampleType::kF32:
      v.type = VoxelType::kF32;
      v.data = std::move(bytes);
      return;
    case SampleType::kI8:
      v.type = VoxelType::kI16;
      v.data = Convert<int8_t, int16_t>(bytes);
      return;
    case SampleType::kI32:
      StoreInt32<int32_t>(bytes, v);
      return;
    case SampleType::kU32:
      StoreInt32<uint32_t>(bytes, v);
      return;
    case SampleType::kF64: {
      const size_t n = bytes.size() / sizeof(double);
      for (size_t i = 0; i < n; ++i) {
        const double x = Load<double>(&bytes[i * sizeof(double)]);
        if (std::isfinite(x) && std::fabs(x) > std::numeric_limits<float>::max())
          throw Error("'" + v.source + "': sample " + std::to_string(i) + " (" + std::to_string(x) +
                      ") is outside the float32 range");
      }
      v.type = VoxelType::kF32;
      v.data = Convert<double, float>(bytes);
      return;
    }
  }
}

void WriteSamplesLittleEndian(const Volume& v, ByteSink& out) {
  const size_t width = VoxelTypeBytes(v.type);
  if (!kHostBigEndian || width == 1) {
    out.Write(v.data);
    return;
  }
  constexpr size_t kChunk = size_t{1} << 22;
  std::vector<uint8_t> buf;
  for (size_t pos = 0; pos < v.data.size(); pos += kChunk) {
    const size_t n = std::min(kChunk, v.data.size() - pos);
    buf.assign(v.data.begin() + static_cast<ptrdiff_t>(pos),
               v.data.begin() + static_cast<ptrdiff_t>(pos + n));
    SwapBytesInPlace(buf, width);
    out.Write(buf);
  }
}

}  // namespace zc::volume
