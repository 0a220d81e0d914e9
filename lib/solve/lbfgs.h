#pragma once
/// \file
/// Limited-memory BFGS (Nocedal & Wright, Algorithm 7.5) with a preconditioner as the initial
/// inverse Hessian: H0 = gamma M^{-1}, gamma = s.y / y.M^{-1}y from the newest correction pair
/// (the Barzilai-Borwein scaling measured in the preconditioner's metric), and the strong Wolfe
/// line search of solve/line_search.h. With a preconditioner close to the Hessian the
/// iteration count does not grow with the problem's conditioning.

#include <Eigen/Core>

#include "solve/gradient_problem.h"

namespace shellspline::solve {

/// Minimises `problem` from x (overwritten with the final iterate, the best one reached).
/// Without a preconditioner, H0 = gamma I and the first step has length 1 / |gradient|.
GradientReport minimize_lbfgs(GradientProblem& problem, Eigen::VectorXd& x,
                              const GradientOptions& options = {},
                              const GradientMonitor& monitor = {});

}  // namespace shellspline::solve
