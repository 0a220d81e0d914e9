#pragma once
/// \file
/// Smooth minimisation with first derivatives: the problem interface, the options, the report
/// and the progress callback shared by L-BFGS (solve/lbfgs.h), gradient descent
/// (solve/gradient_descent.h) and truncated Newton (solve/truncated_newton.h).

#include <Eigen/Core>

#include <limits>

#include <functional>
#include <string>

namespace shellspline::solve {

/// A function to minimise through its value and gradient, optionally with a preconditioner
/// (an approximation M of its Hessian that is cheap to invert).
class GradientProblem {
 public:
  virtual ~GradientProblem() = default;
  /// f(x), and its gradient into `gradient` when that is not null. +inf or NaN where f is
  /// undefined (line searches then shorten the step).
  virtual double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) = 0;
  /// z = M^{-1} r for a symmetric positive definite M near the Hessian at the last accepted
  /// iterate. \return false when there is no preconditioner (z is then ignored).
  virtual bool precondition(const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    (void)r;
    (void)z;
    return false;
  }
  /// Called with every accepted iterate (its value and gradient were evaluated last or
  /// earlier) before the next direction is chosen: the place to refresh a preconditioner.
  virtual void accept(const Eigen::VectorXd& x, int iteration) {
    (void)x;
    (void)iteration;
  }
};

/// Options of minimize_lbfgs, minimize_gradient_descent and minimize_truncated_newton, with
/// the tools' defaults.
struct GradientOptions {
  double tolerance = 1e-6;          ///< converged when |gradient| <= tolerance * |initial gradient|
  double absolute_tolerance = 0.0;  ///< ... or when |gradient| <= this
  int max_iterations = 1000;        ///< iterations (accepted steps) at most
  int memory = 8;                   ///< L-BFGS: correction pairs kept
  double armijo = 1e-4;             ///< sufficient-decrease constant c1
  double curvature = 0.9;           ///< L-BFGS: strong Wolfe curvature constant c2
  int max_line_search = 30;         ///< function evaluations at most per line search
  double initial_step = 1.0;        ///< gradient descent: first step length along -gradient
  double step_growth = 2.0;         ///< gradient descent: step length factor after a success
  int max_inner_iterations = 200;   ///< truncated Newton: conjugate-gradient steps per iteration
  double forcing = 0.1;             ///< truncated Newton: largest relative residual of B d = -g
  /// Truncated Newton: the first trust radius (Euclidean norm of a step); infinite: the first
  /// step is limited only when it fails.
  double initial_radius = std::numeric_limits<double>::infinity();
};

/// What a minimisation reached.
struct GradientReport {
  bool converged = false;
  int iterations = 0;   ///< accepted steps
  int evaluations = 0;  ///< calls of GradientProblem::evaluate
  double value = 0.0;   ///< f at the final x
  double initial_gradient_norm = 0.0;
  double gradient_norm = 0.0;  ///< |gradient| at the final x
  std::string stop_reason;     ///< "converged", "iteration limit", "line search failed", ...
};

/// Called after every accepted step: iteration, f, |gradient|, step length.
using GradientMonitor = std::function<void(int, double, double, double)>;

/// The start every minimiser shares: f and its gradient at x (into `value` and `gradient`), the
/// report's first evaluation and gradient norms.
/// \return the gradient norm to reach (relative and absolute tolerance of `options`), or -1
///         when f or its gradient is not finite at x
double start_minimization(GradientProblem& problem, const Eigen::VectorXd& x,
                          const GradientOptions& options, double& value, Eigen::VectorXd& gradient,
                          GradientReport& report);

}  // namespace shellspline::solve
