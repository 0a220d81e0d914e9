#pragma once
/// \file
/// How far a shell can move along a displacement before one of its triangles turns over.

#include <vector>

#include "mesh/topology.h"

namespace shellspline::mesh {

/// The least t in (0, 1] at which some triangle of positions + t * displacement stands
/// perpendicular to its normal at t = 0, or 1 when none does. Beyond it the triangle turns
/// over and the dihedral angles at its edges jump by about pi. Each triangle's normal is
/// quadratic in t, so the crossing is a root of a quadratic.
/// \param positions     #V*3
/// \param displacement  #V*3
/// \pre no triangle of `positions` is degenerate
double fraction_before_flip(const Topology& topology, const std::vector<double>& positions,
                            const std::vector<double>& displacement);

}  // namespace shellspline::mesh
