#pragma once
/// \file
/// Truncated (inexact) Newton with a matrix-free model Hessian in a trust region (Steihaug's
/// conjugate gradients, Nocedal & Wright, Algorithms 4.1 and 7.2): each step solves B d = -g
/// by preconditioned conjugate gradients only as far as the forcing term
/// min(forcing, sqrt(|g| / |g_0|)) asks (never tighter than the tolerance needs), stopping at
/// the trust radius or at negative curvature. A step is taken when f decreases by at least a
/// tenth of the model's prediction; the radius shrinks after a poor step and grows after a good
/// one that reached it. Far from the minimiser of a strongly nonlinear f (periodic shell
/// splines) this keeps steps where the model holds; near it the full Newton steps are taken.
/// The inner iterations cost products with B, not evaluations of f.

#include <Eigen/Core>

#include "solve/gradient_problem.h"

namespace shellspline::solve {

/// A GradientProblem with products by a symmetric positive semidefinite model of its Hessian.
class CurvatureProblem : public GradientProblem {
 public:
  /// Prepares products with the model Hessian at x. Called once per iteration, right after
  /// evaluate(x, gradient) at the same x (and accept(x, iteration)).
  virtual void prepare_model(const Eigen::VectorXd& x) = 0;
  /// B v with the prepared model.
  virtual Eigen::VectorXd model_product(const Eigen::VectorXd& v) = 0;
};

/// Work counters of minimize_truncated_newton beyond GradientReport.
struct TruncatedNewtonReport : GradientReport {
  int inner_iterations = 0;  ///< conjugate-gradient iterations (products with B) in all
};

/// Minimises `problem` from x (overwritten with the final iterate, the best one reached).
/// Uses GradientOptions::max_inner_iterations and forcing; the preconditioner of the problem
/// (if any) preconditions the conjugate gradients.
TruncatedNewtonReport minimize_truncated_newton(CurvatureProblem& problem, Eigen::VectorXd& x,
                                                const GradientOptions& options = {},
                                                const GradientMonitor& monitor = {});

}  // namespace shellspline::solve
