#pragma once
/// \file
/// Discrete geodesics (paper section 3): the minimiser of E_K = K sum_k W[s_{k-1}, s_k] over
/// the interior shells with both ends fixed, by Newton's method on the whole path; and the
/// geodesic midpoint argmin_s W[a, s] + W[s, b] (eq. 8) as a warm-startable solver that keeps
/// its factorization for adjoint solves (the nonlinear spline's gradient, eqs. 13-17).

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "shells/deformation_energy.h"
#include "solve/newton.h"

namespace shellspline::geodesic {

/// s_1 .. s_{K-1} on the straight line from a to b. \pre steps >= 2
std::vector<Eigen::VectorXd> linear_path(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                         int steps);

/// A discrete geodesic and how the solve went.
struct GeodesicSolution {
  std::vector<Eigen::VectorXd> shells;  ///< s_0 .. s_K (the ends as given)
  std::vector<double> step_energies;    ///< W[s_{k-1}, s_k], k = 1 .. K
  double path_energy = 0.0;             ///< E_K = K sum of step_energies
  solve::NewtonReport report;
};

/// Minimises E_K over s_1 .. s_{K-1} from `initial` (K - 1 shells, e.g. linear_path). The
/// coordinates of `fixed_vertices` keep their initial values; without fixed vertices and for a
/// rigid-motion invariant energy, every interior shell ends with the zeroth and first moments of
/// its initial guess (geodesic/rigid_gauge.h). Returns the best path reached even when Newton
/// did not converge (report.converged tells).
/// \throw Error (exit 3) for fixed vertices on a line.
GeodesicSolution discrete_geodesic(const shells::DeformationEnergy& energy,
                                   const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                   std::vector<Eigen::VectorXd> initial,
                                   const std::vector<std::uint32_t>& fixed_vertices,
                                   const solve::NewtonOptions& options = {},
                                   const solve::NewtonMonitor& monitor = {});

/// The geodesic midpoint argmin_s W[a, s] + W[s, b], solved by Newton from a warm start.
/// One solver per midpoint: it chooses its gauge (held coordinates) at the first solve and keeps
/// it, so its symbolic factorization is reused by every later solve. Distinct solvers may run
/// concurrently on one energy (e.g. a parallel loop over the spline's k).
class MidpointSolver {
 public:
  MidpointSolver(const shells::DeformationEnergy& energy,
                 std::vector<std::uint32_t> fixed_vertices);

  /// Solves from `s` (the warm start, also the reference of the moment constraints) and
  /// overwrites it with the midpoint.
  solve::NewtonReport solve(const Eigen::VectorXd& a, const Eigen::VectorXd& b, Eigen::VectorXd& s,
                            const solve::NewtonOptions& options = {});

  /// Factorizes A = W_,22[a, s] + W_,11[s, b] restricted to the free coordinates.
  /// \return false when A is not positive definite there.
  bool factorize(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const Eigen::VectorXd& s);
  /// Solves A p = rhs on the free coordinates (held coordinates of rhs are ignored, those of p
  /// are 0): the adjoint solve of eq. 16 in this solver's gauge. \pre factorize() succeeded (at the
  /// midpoint, for the adjoint).
  Eigen::VectorXd solve_hessian(const Eigen::VectorXd& rhs) const;

  /// The coordinates the solver moves (empty before the first solve).
  const std::vector<int>& free_coordinates() const { return free_; }

 private:
  const shells::DeformationEnergy& energy_;
  std::vector<std::uint32_t> fixed_vertices_;
  std::vector<int> free_;
  solve::NewtonSolver newton_;
  bool factorized_ = false;
};

}  // namespace shellspline::geodesic
