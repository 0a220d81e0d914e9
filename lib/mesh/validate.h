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

}  // namespace shellspline::mesh
