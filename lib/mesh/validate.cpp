#include "mesh/validate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cl/element_shim.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/vector_clones.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_geometry.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::mesh {
namespace {

/// The smallest i in [begin, end) with bad(i), or `none`. The range is first tested whole, in a
/// loop without exits that vectorises; the search runs only when something failed.
template <typename Predicate>
std::size_t first_failure_in(std::size_t begin, std::size_t end, std::size_t none,
                             const Predicate& bad) {
  unsigned any = 0;
#pragma omp simd reduction(| : any)
  for (std::size_t i = begin; i < end; ++i) any |= bad(i) ? 1u : 0u;
  if (any == 0) return none;
  std::size_t i = begin;
  while (!bad(i)) ++i;
  return i;
}

/// The smallest i in [0, count) with bad(i), or count; the same at any thread count. Small
/// meshes are checked on the calling thread: waking (and then idling) OpenMP threads costs
/// more than it saves there, e.g. when packing many small meshes.
template <typename Predicate>
std::size_t first_failure(std::size_t count, const Predicate& bad) {
  constexpr std::size_t serial_below = std::size_t{1} << 16;
  if (count < serial_below) return first_failure_in(0, count, count, bad);
  constexpr std::size_t chunks = 64;
  std::size_t first[chunks];
  parallel_for(chunks, [&](std::size_t chunk) {
    first[chunk] =
        first_failure_in(count * chunk / chunks, count * (chunk + 1) / chunks, count, bad);
  });
  return *std::min_element(first, first + chunks);
}

/// Whether `value` is finite, in comparisons that vectorise (std::isfinite does not).
bool finite(double value) {
  return std::fabs(value) <= std::numeric_limits<double>::max();
}

/// The test of check_triangles for one face: degenerate by its area against its longest
/// side, or not finite.
inline bool is_bad_triangle(const std::uint32_t* edges, const double* lengths, double area) {
  const double longest =
      std::max(std::max(lengths[edges[0]], lengths[edges[1]]), lengths[edges[2]]);
  return !(area > degenerate_area_tolerance * longest * longest) || !finite(area + longest);
}

/// Whether any of the first `face_count` faces fails is_bad_triangle: one loop without exits,
/// compiled for AVX2 as well (lta-encode runs it on every frame, inside a frame thread).
SHELLSPLINE_VECTOR_CLONES
bool any_bad_triangle(std::size_t face_count, const std::uint32_t* face_edges,
                      const double* lengths, const double* areas) {
  unsigned any = 0;
#pragma omp simd reduction(| : any)
  for (std::size_t f = 0; f < face_count; ++f)
    any |= is_bad_triangle(face_edges + 3 * f, lengths, areas[f]) ? 1u : 0u;
  return any != 0;
}

}  // namespace

void check_shell(const Topology& topology, const std::vector<double>& positions,
                 const std::string& where) {
  if (positions.size() != 3 * topology.vertex_count)
    throw_bad_input(where, std::to_string(positions.size() / 3) + " vertices, expected " +
                               std::to_string(topology.vertex_count));
  const std::size_t coordinate =
      first_failure(positions.size(), [&](std::size_t i) { return !std::isfinite(positions[i]); });
  if (coordinate < positions.size())
    throw_bad_input(
        where, "vertex " + std::to_string(coordinate / 3) + " has a coordinate that is not finite");
  const std::size_t face = first_failure(topology.face_count(), [&](std::size_t f) {
    const element::double3 a = element::vload3(topology.faces[3 * f], positions.data());
    const element::double3 b = element::vload3(topology.faces[3 * f + 1], positions.data());
    const element::double3 c = element::vload3(topology.faces[3 * f + 2], positions.data());
    const double longest_squared = std::max(
        {element::dot(b - a, b - a), element::dot(c - b, c - b), element::dot(a - c, a - c)});
    return !(element::ss_triangle_area(a, b, c) > degenerate_area_tolerance * longest_squared);
  });
  if (face < topology.face_count())
    throw_bad_input(where, "face " + std::to_string(face) + " is degenerate (zero area)");
}

void check_triangles(const Topology& topology, const std::vector<double>& lengths,
                     const std::vector<double>& areas, const std::string& where) {
  const std::size_t face_count = topology.face_count();
  if (!any_bad_triangle(face_count, topology.face_edges.data(), lengths.data(), areas.data()))
    return;
  const std::size_t face = first_failure(face_count, [&](std::size_t f) {
    return is_bad_triangle(&topology.face_edges[3 * f], lengths.data(), areas[f]);
  });
  const double longest =
      std::max({lengths[topology.face_edges[3 * face]], lengths[topology.face_edges[3 * face + 1]],
                lengths[topology.face_edges[3 * face + 2]]});
  if (!std::isfinite(areas[face] + longest))
    throw_bad_input(
        where, "face " + std::to_string(face) + ": its area is not finite (coordinates too large)");
  throw_bad_input(where, "face " + std::to_string(face) + " is degenerate (zero area)");
}

}  // namespace shellspline::mesh
