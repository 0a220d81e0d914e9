#pragma once
/// \file
/// Checks of one shell's geometry against its connectivity.

#include <string>
#include <vector>

#include "mesh/topology.h"

namespace shellspline::mesh {

/// Relative area below which a triangle counts as degenerate: area < tol * (longest side)^2.
inline constexpr double degenerate_area_tolerance = 1e-12;

/// Checks that `positions` (#V*3) are finite and that no triangle is degenerate.
/// \throw Error (exit 3) naming `where` and the first offending vertex or face.
void check_shell(const Topology& topology, const std::vector<double>& positions,
                 const std::string& where);

/// The degenerate-triangle test of check_shell, from a shell's edge lengths and triangle areas
/// for callers that compute them anyway (lta-encode).
/// \param lengths #E in edge order;  \param areas #F
/// \throw Error (exit 3) naming `where` and the first degenerate face (or one whose area or
///        sides are not finite, i.e. coordinates too large).
void check_triangles(const Topology& topology, const std::vector<double>& lengths,
                     const std::vector<double>& areas, const std::string& where);

}  // namespace shellspline::mesh
