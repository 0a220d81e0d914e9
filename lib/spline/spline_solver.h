#pragma once
/// \file
/// The nonlinear spline (paper, sections 5, 6 and 8): minimises F_K (+ sigma E_K) over the free
/// shells from an initial guess by truncated Newton with the exact Hessian (default), L-BFGS,
/// or the paper's gradient descent with step-size control (the baseline); see
/// docs/method-choices.md, "Nonlinear spline".

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "shells/deformation_energy.h"
#include "solve/gradient_problem.h"
#include "spline/spline_energy.h"

namespace shellspline::spline {

/// The optimisers of spline-solve's --optimizer.
enum class Optimizer {
  newton,            ///< truncated Newton (conjugate gradients) with the exact Hessian
  lbfgs,             ///< L-BFGS
  gradient_descent,  ///< the paper's gradient descent with step-size control
};

/// "newton", "lbfgs", "gradient-descent".
std::string to_string(Optimizer optimizer);
/// \throw Error (exit 2) for another word.
Optimizer parse_optimizer(const std::string& word);

/// Options of minimize_spline, with the defaults of spline-solve.
struct SplineOptions {
  Optimizer optimizer = Optimizer::newton;
  solve::GradientOptions gradient;  ///< tolerance (relative gradient norm) 1e-6, iterations
  SplineEnergyOptions energy;       ///< sigma, midpoint solves, midpoint prediction
  /// Newton and L-BFGS: precondition by the midpoint Hessians (block Jacobi, see
  /// SplineEnergy::midpoint_preconditioner).
  bool precondition = true;
  /// Newton: the first trust radius as an RMS displacement of the free vertices, relative to
  /// the RMS radius of the first held shell; 0: no limit until a step fails.
  double first_radius = 0.1;
};

/// What minimize_spline reached.
struct SplineReport {
  solve::GradientReport optimizer;
  double spline_energy = 0.0;          ///< F_K of the result
  double initial_spline_energy = 0.0;  ///< F_K of the initial guess
  double path_energy = 0.0;            ///< E_K of the result
  SplineEnergyStatistics statistics;
  int hessian_products = 0;           ///< Newton: conjugate-gradient iterations in all
  double hessian_seconds = 0.0;       ///< Newton: preparing the Hessians (wall)
  double product_seconds = 0.0;       ///< Newton: products with them (wall)
  double precondition_seconds = 0.0;  ///< applying the preconditioner (wall)
  double seconds = 0.0;               ///< wall time in all
};

/// Called after every accepted step: iteration, F_K (+ sigma E_K), |gradient|.
using SplineMonitor = std::function<void(int, double, double)>;

/// Minimises from `shells` (all frames of `frames`: the held ones and the initial guess),
/// overwritten with the best spline reached; held shells are not touched. Without fixed
/// vertices and for a rigid-motion invariant energy every free shell ends with the zeroth and
/// first moments of its initial guess (F_K does not change under rigid motions of a shell).
/// \throw Error (exit 3) for fixed vertices on a line.
SplineReport minimize_spline(const shells::DeformationEnergy& energy, const SplineFrames& frames,
                             std::vector<Eigen::VectorXd>& shells,
                             const std::vector<std::uint32_t>& fixed_vertices,
                             const SplineOptions& options = {}, const SplineMonitor& monitor = {});

}  // namespace shellspline::spline
