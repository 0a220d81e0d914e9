#include "mesh/triangle_flips.h"

#include <algorithm>
#include <cmath>

#include "cl/element_shim.h"

namespace shellspline::mesh {
namespace {

/// The least root in (0, 1] of a + b t + c t^2 with a > 0, or 1 when there is none.
double first_root_in_unit_interval(double a, double b, double c) {
  if (c == 0.0) return b < 0.0 ? std::min(1.0, -a / b) : 1.0;
  const double discriminant = b * b - 4.0 * a * c;
  if (discriminant < 0.0) return 1.0;  // c > 0 here: the quadratic stays positive
  // The two roots without cancellation: q / c and a / q.
  const double q = -0.5 * (b + std::copysign(std::sqrt(discriminant), b));
  double first = 1.0;
  for (const double root : {q / c, q != 0.0 ? a / q : -1.0})
    if (root > 0.0) first = std::min(first, root);
  return first;
}

}  // namespace

double fraction_before_flip(const Topology& topology, const std::vector<double>& positions,
                            const std::vector<double>& displacement) {
  using element::cross;
  using element::dot;
  using element::vload3;
  double fraction = 1.0;
  for (std::size_t f = 0; f < topology.face_count(); ++f) {
    const std::uint32_t* corner = &topology.faces[3 * f];
    const element::double3 a = vload3(corner[0], positions.data());
    const element::double3 da = vload3(corner[0], displacement.data());
    const element::double3 u = vload3(corner[1], positions.data()) - a;
    const element::double3 v = vload3(corner[2], positions.data()) - a;
    const element::double3 du = vload3(corner[1], displacement.data()) - da;
    const element::double3 dv = vload3(corner[2], displacement.data()) - da;
    // n(t) = (u + t du) x (v + t dv); its component along n(0) is a + b t + c t^2.
    const element::double3 normal = cross(u, v);
    const double along = dot(normal, normal);
    const double linear = dot(normal, cross(u, dv) + cross(du, v));
    const double quadratic = dot(normal, cross(du, dv));
    fraction = std::min(fraction, first_root_in_unit_interval(along, linear, quadratic));
  }
  return fraction;
}

}  // namespace shellspline::mesh
