#pragma once
/// \file
/// Gradient descent with step-size control, the optimiser of the paper's section 8 (kept as the
/// baseline of the nonlinear spline): steps along -gradient, an Armijo backtracking search that
/// halves the step, and a step that grows by GradientOptions::step_growth after each success.

#include <Eigen/Core>

#include "solve/gradient_problem.h"

namespace shellspline::solve {

/// Minimises `problem` from x (overwritten with the final iterate, the best one reached).
/// The preconditioner is not used.
GradientReport minimize_gradient_descent(GradientProblem& problem, Eigen::VectorXd& x,
                                         const GradientOptions& options = {},
                                         const GradientMonitor& monitor = {});

}  // namespace shellspline::solve
