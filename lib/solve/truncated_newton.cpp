#include "solve/truncated_newton.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace shellspline::solve {
namespace {

/// z = M^{-1} r with the problem's preconditioner, or z = r.
Eigen::VectorXd preconditioned(GradientProblem& problem, const Eigen::VectorXd& r) {
  Eigen::VectorXd z;
  if (!problem.precondition(r, z)) z = r;
  return z;
}

}  // namespace

TruncatedNewtonReport minimize_truncated_newton(CurvatureProblem& problem, Eigen::VectorXd& x,
                                                const GradientOptions& options,
                                                const GradientMonitor& monitor) {
  TruncatedNewtonReport report;
  Eigen::VectorXd gradient(x.size()), trial_gradient(x.size()), trial;
  double value = problem.evaluate(x, &gradient);
  report.evaluations = 1;
  report.value = value;
  report.initial_gradient_norm = report.gradient_norm = gradient.norm();
  const auto finish = [&](bool converged, const char* reason) {
    report.converged = converged;
    report.stop_reason = reason;
    return report;
  };
  if (!std::isfinite(value) || !std::isfinite(report.gradient_norm))
    return finish(false, "the starting point is not admissible");
  const double target =
      std::max(options.tolerance * report.initial_gradient_norm, options.absolute_tolerance);
  const double rounding = 16.0 * std::numeric_limits<double>::epsilon();
  problem.accept(x, 0);
  for (;;) {
    if (report.gradient_norm <= target || report.gradient_norm == 0.0)
      return finish(true, "converged");
    if (report.iterations >= options.max_iterations) return finish(false, "iteration limit");

    // Step 1: B d = -g by preconditioned conjugate gradients, to the forcing tolerance.
    problem.prepare_model(x);
    // Eisenstat & Walker's forcing sqrt(|g| / |g_0|), capped, and no tighter than the outer
    // tolerance needs (half of target / |g|): the last step does not over-solve.
    const double forcing = std::min(
        options.forcing,
        std::max(std::sqrt(report.gradient_norm / report.initial_gradient_norm),
                 0.5 * target / report.gradient_norm));
    Eigen::VectorXd direction = Eigen::VectorXd::Zero(x.size());
    Eigen::VectorXd residual = -gradient;
    Eigen::VectorXd z = preconditioned(problem, residual);
    Eigen::VectorXd search = z;
    double rz = residual.dot(z);
    for (int i = 0; i < options.max_inner_iterations; ++i) {
      const Eigen::VectorXd product = problem.model_product(search);
      ++report.inner_iterations;
      const double curvature = search.dot(product);
      if (!(curvature > 0.0)) {
        // No curvature along this direction: keep what was reached (at first, the
        // preconditioned steepest descent direction).
        if (i == 0) direction = z;
        break;
      }
      const double alpha = rz / curvature;
      direction += alpha * search;
      residual -= alpha * product;
      if (residual.norm() <= forcing * report.gradient_norm) break;
      z = preconditioned(problem, residual);
      const double rz_next = residual.dot(z);
      search = z + (rz_next / rz) * search;
      rz = rz_next;
    }
    double slope = gradient.dot(direction);
    if (!(slope < 0.0) || !direction.allFinite()) {
      direction = -preconditioned(problem, gradient);
      slope = gradient.dot(direction);
    }

    // Step 2: Armijo backtracking from the full step, by safeguarded quadratic interpolation;
    // a decrease below the rounding of f counts as none.
    double step = 1.0, trial_value = value;
    bool accepted = false;
    for (int attempt = 0; attempt < options.max_line_search; ++attempt) {
      trial = x + step * direction;
      trial_value = problem.evaluate(trial, &trial_gradient);
      ++report.evaluations;
      if (std::isfinite(trial_value) &&
          trial_value <= value + options.armijo * step * slope + rounding * std::abs(value)) {
        accepted = true;
        break;
      }
      const double curvature = trial_value - value - step * slope;
      const double interpolated = std::isfinite(trial_value) && curvature > 0.0
                                      ? -slope * step * step / (2.0 * curvature)
                                      : 0.5 * step;
      step = std::clamp(interpolated, 0.1 * step, 0.5 * step);
    }
    if (!accepted) return finish(false, "line search failed");
    x = trial;
    value = trial_value;
    gradient.swap(trial_gradient);
    report.value = value;
    report.gradient_norm = gradient.norm();
    ++report.iterations;
    problem.accept(x, report.iterations);
    if (monitor) monitor(report.iterations, value, report.gradient_norm, step);
  }
}

}  // namespace shellspline::solve
