#pragma once
/// \file
/// The rigid motion (rotation and translation) that best aligns one shell with another in the
/// least-squares sense over its vertices: Kabsch's method through a 3x3 SVD.

#include <array>
#include <vector>

namespace shellspline::mesh {

/// y = rotation * x + translation; rotation is row-major and proper (det = +1).
struct RigidMotion {
  std::array<double, 9> rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> translation{0, 0, 0};
};

/// The proper rigid motion M minimising sum_v |M(source_v) - target_v|^2 (all vertices weighted
/// equally). For degenerate inputs (all points on a line) any minimiser is returned.
/// \param source #V*3 positions;  \param target #V*3 positions
/// \pre source.size() == target.size(), a multiple of 3
RigidMotion best_rigid_motion(const std::vector<double>& source, const std::vector<double>& target);

/// Applies `motion` to every vertex of `positions` (#V*3) in place.
void apply_rigid_motion(const RigidMotion& motion, std::vector<double>& positions);

}  // namespace shellspline::mesh
