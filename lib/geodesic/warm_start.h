#pragma once
/// \file
/// The default initial guess of the geodesic solvers: interpolation of per-face deformation
/// gradients with their rotations slerped (Alexa et al. 2000; Xu et al. 2005), integrated by one
/// sparse least-squares solve per frame. Unlike linear interpolation of positions it does not
/// shrink bent or rotated parts, so Newton starts near the geodesic (docs/method-choices.md,
/// "Initial guess").

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "mesh/topology.h"

namespace shellspline::geodesic {

/// s_1 .. s_{K-1} between a and b: each face's deformation gradient T = R S (polar) is
/// interpolated as slerp(I, R, t) ((1 - t) I + t S), and the shell whose edges best follow the
/// interpolated gradients (least squares over the faces' edges) is taken, with the fixed
/// vertices on the straight line from a to b (without fixed vertices: the centroid).
/// \pre steps >= 2
std::vector<Eigen::VectorXd> rotation_interpolated_path(
    const mesh::Topology& topology, const Eigen::VectorXd& a, const Eigen::VectorXd& b, int steps,
    const std::vector<std::uint32_t>& fixed_vertices);

}  // namespace shellspline::geodesic
