#include "common/volume/samples.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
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

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return buf;
}

// 32-bit integers: exact 16-bit storage when the values allow it, else float (a notice says
// which, and the largest rounding error).
template <typename T>
void StoreInt32(const std::vector<uint8_t>& bytes, Volume& v, const char* from) {
  const size_t n = bytes.size() / sizeof(T);
  T lo = std::numeric_limits<T>::max(), hi = std::numeric_limits<T>::lowest();
  for (size_t i = 0; i < n; ++i) {
    const T x = Load<T>(&bytes[i * sizeof(T)]);
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  const int64_t lo64 = static_cast<int64_t>(lo), hi64 = static_cast<int64_t>(hi);
  const std::string range =
      n == 0 ? "no values" : "values " + Num(double(lo64)) + ".." + Num(double(hi64));
  if (n == 0 || (lo64 >= 0 && hi64 <= 65535)) {
    v.type = VoxelType::kU16;
    v.data = Convert<T, uint16_t>(bytes);
    v.notices.push_back("'" + v.source + "': " + from + " stored as u16, exactly (" + range + ")");
  } else if (lo64 >= -32768 && hi64 <= 32767) {
    v.type = VoxelType::kI16;
    v.data = Convert<T, int16_t>(bytes);
    v.notices.push_back("'" + v.source + "': " + from + " stored as i16, exactly (" + range + ")");
  } else {
    v.type = VoxelType::kF32;
    v.data = Convert<T, float>(bytes);
    double worst = 0;
    for (size_t i = 0; i < n; ++i) {
      const T x = Load<T>(&bytes[i * sizeof(T)]);
      worst = std::max(
          worst, std::fabs(static_cast<double>(static_cast<float>(x)) - static_cast<double>(x)));
    }
    v.notices.push_back("'" + v.source + "': " + from + " stored as f32 (" + range +
                        " do not fit 16 bits); largest rounding error " + Num(worst) +
                        (worst == 0 ? " (exact)" : ""));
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
      v.notices.push_back("'" + v.source + "': int8 stored as i16, exactly");
      return;
    case SampleType::kI32:
      StoreInt32<int32_t>(bytes, v, "int32");
      return;
    case SampleType::kU32:
      StoreInt32<uint32_t>(bytes, v, "uint32");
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
      double worst = 0, worst_rel = 0;
      for (size_t i = 0; i < n; ++i) {
        const double x = Load<double>(&bytes[i * sizeof(double)]);
        const double e = std::fabs(static_cast<double>(static_cast<float>(x)) - x);
        worst = std::max(worst, e);
        if (x != 0) worst_rel = std::max(worst_rel, e / std::fabs(x));
      }
      v.notices.push_back("'" + v.source + "': float64 stored as f32; largest rounding error " +
                          Num(worst) + " (relative " + Num(worst_rel) + ")");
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
