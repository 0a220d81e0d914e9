#pragma once
/// \file
/// The shape quality of a triangle, shared by the decimation and the degeneration checks.

#include <cmath>

#include "cl/element_shim.h"

namespace shellspline::multires {

/// 4 sqrt(3) area / (sum of squared sides): 1 for an equilateral triangle, 0 for a degenerate one.
inline double triangle_quality(element::double3 a, element::double3 b, element::double3 c) {
  const double twice_area = element::length(element::cross(b - a, c - a));
  const double squares =
      element::dot(b - a, b - a) + element::dot(c - b, c - b) + element::dot(a - c, a - c);
  return squares > 0 ? 2.0 * std::sqrt(3.0) * twice_area / squares : 0.0;
}

}  // namespace shellspline::multires
