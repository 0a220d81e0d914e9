#pragma once
/// \file
/// How the solvers remove the rigid motions of a free shell (docs/method-choices.md, "Rigid
/// motions"): fixed vertices are eliminated; without them, Newton works on a slice that holds
/// six coordinates of three far-apart vertices, and the converged shell is then moved rigidly
/// so that its zeroth and first moments match those of its reference (the initial guess).

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace shellspline::geodesic {

/// The coordinates (indices into a 3#V shell vector) that a solver moves, sorted.
/// \param fixed_vertices  vertices held in place (the stack's mask), sorted
/// \param pin_rigid_motion when no vertex is fixed: also hold six coordinates of `shell` that
///                         remove the rigid motions (for rigid-motion invariant energies)
/// \throw Error (exit 3) when the fixed vertices lie on a line (they do not fix the rotations)
///        and the energy is rigid-motion invariant.
std::vector<int> free_coordinates(const Eigen::VectorXd& shell,
                                  const std::vector<std::uint32_t>& fixed_vertices,
                                  bool pin_rigid_motion);

/// Moves `shell` by the rigid motion that makes its zeroth and first moments those of
/// `reference`: sum_v y_v = sum_v r_v and sum_v (r_v - r_c) x y_v = 0 (r_c the centroid of the
/// reference); the rotation is the proper Kabsch rotation onto the reference.
void align_moments(Eigen::VectorXd& shell, const Eigen::VectorXd& reference);

/// The moment residuals of `shell` against `reference` (6 numbers, see align_moments), for tests.
Eigen::Matrix<double, 6, 1> moment_residual(const Eigen::VectorXd& shell,
                                            const Eigen::VectorXd& reference);

}  // namespace shellspline::geodesic
