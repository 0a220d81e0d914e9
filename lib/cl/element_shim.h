#pragma once
/// \file
/// The C++ side of the element formulas in kernels/*.h: the few OpenCL C vector types and
/// built-ins those headers use, so that one source compiles both as OpenCL C (in kernels)
/// and as C++ (the CPU path). Include the kernel headers through this file only:
///
///     #include "cl/element_shim.h"
///     SHELLSPLINE_ELEMENT_HEADER_BEGIN
///     #include "element_geometry.h"
///     SHELLSPLINE_ELEMENT_HEADER_END

#include <cmath>
#include <cstddef>

namespace shellspline::element {

using std::acos;
using std::atan2;
using std::copysign;
using std::fabs;
using std::fmax;
using std::fmin;
using std::signbit;
using std::sqrt;
using uint = unsigned int;
using ulong = unsigned long;

struct double3 {
  double x, y, z;
};

inline double3 make_double3(double x, double y, double z) {
  return {x, y, z};
}
inline double3 operator+(double3 a, double3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline double3 operator-(double3 a, double3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline double3 operator-(double3 a) {
  return {-a.x, -a.y, -a.z};
}
inline double3 operator*(double s, double3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
inline double3 operator*(double3 a, double s) {
  return {s * a.x, s * a.y, s * a.z};
}
inline double3 operator/(double3 a, double s) {
  return {a.x / s, a.y / s, a.z / s};
}
inline double3& operator+=(double3& a, double3 b) {
  return a = a + b;
}
inline double3& operator-=(double3& a, double3 b) {
  return a = a - b;
}
inline double dot(double3 a, double3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline double3 cross(double3 a, double3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(double3 a) {
  return std::sqrt(dot(a, a));
}
inline double3 normalize(double3 a) {
  return a / length(a);
}
inline double3 vload3(std::size_t index, const double* data) {
  return {data[3 * index], data[3 * index + 1], data[3 * index + 2]};
}
inline void vstore3(double3 value, std::size_t index, double* data) {
  data[3 * index] = value.x;
  data[3 * index + 1] = value.y;
  data[3 * index + 2] = value.z;
}

}  // namespace shellspline::element

#define SHELLSPLINE_ELEMENT_HEADER_BEGIN namespace shellspline::element {
#define SHELLSPLINE_ELEMENT_HEADER_END }
