// Small fixed-size vectors in double and float precision.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace zc {

template <typename T>
struct Vec3T {
  T x{}, y{}, z{};

  constexpr T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr T operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  constexpr Vec3T operator+(const Vec3T& o) const { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3T operator-(const Vec3T& o) const { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3T operator*(T s) const { return {x * s, y * s, z * s}; }
  constexpr Vec3T operator/(T s) const { return {x / s, y / s, z / s}; }
  constexpr Vec3T Mul(const Vec3T& o) const { return {x * o.x, y * o.y, z * o.z}; }
  constexpr Vec3T Div(const Vec3T& o) const { return {x / o.x, y / o.y, z / o.z}; }
  constexpr bool operator==(const Vec3T&) const = default;
};

using Vec3d = Vec3T<double>;
using Vec3f = Vec3T<float>;
using Vec3i = Vec3T<int64_t>;

inline double Dot(const Vec3d& a, const Vec3d& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline Vec3d Cross(const Vec3d& a, const Vec3d& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double Length(const Vec3d& a) {
  return std::sqrt(Dot(a, a));
}
inline Vec3d Normalize(const Vec3d& a) {
  return a / Length(a);
}

}  // namespace zc
