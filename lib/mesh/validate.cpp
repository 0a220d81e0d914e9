#include "mesh/validate.h"

#include <algorithm>
#include <cmath>

#include "cl/element_shim.h"
#include "common/error.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_geometry.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::mesh {

void check_shell(const Topology& topology, const std::vector<double>& positions,
                 const std::string& where) {
  if (positions.size() != 3 * topology.vertex_count)
    throw_bad_input(where, std::to_string(positions.size() / 3) + " vertices, expected " +
                               std::to_string(topology.vertex_count));
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (!std::isfinite(positions[i]))
      throw_bad_input(where, "vertex " + std::to_string(i / 3) + " has a coordinate that is not finite");
  for (std::size_t f = 0; f < topology.face_count(); ++f) {
    const element::double3 a = element::vload3(topology.faces[3 * f], positions.data());
    const element::double3 b = element::vload3(topology.faces[3 * f + 1], positions.data());
    const element::double3 c = element::vload3(topology.faces[3 * f + 2], positions.data());
    const double longest = std::max({element::length(b - a), element::length(c - b),
                                     element::length(a - c)});
    if (element::ss_triangle_area(a, b, c) <= degenerate_area_tolerance * longest * longest)
      throw_bad_input(where, "face " + std::to_string(f) + " is degenerate (zero area)");
  }
}

}  // namespace shellspline::mesh
