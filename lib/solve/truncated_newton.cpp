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

/// The step to the trust region's boundary from `direction` along `search`: the tau >= 0 with
/// |direction + tau search| = radius.
double boundary_step(const Eigen::VectorXd& direction, const Eigen::VectorXd& search,
                     double radius) {
  const double a = search.squaredNorm();
  const double b = 2.0 * direction.dot(search);
  const double c = direction.squaredNorm() - radius * radius;
  if (!(a > 0.0)) return 0.0;
  return (-b + std::sqrt(std::max(0.0, b * b - 4.0 * a * c))) / (2.0 * a);
}

}  // namespace

TruncatedNewtonReport minimize_truncated_newton(CurvatureProblem& problem, Eigen::VectorXd& x,
                                                const GradientOptions& options,
                                                const GradientMonitor& monitor) {
  TruncatedNewtonReport report;
  Eigen::VectorXd gradient, trial_gradient(x.size()), trial;
  double value = 0.0;
  const double target = start_minimization(problem, x, options, value, gradient, report);
  const auto finish = [&](bool converged, const char* reason) {
    report.converged = converged;
    report.stop_reason = reason;
    return report;
  };
  if (target < 0.0) return finish(false, "the starting point is not admissible");
  const double rounding = 16.0 * std::numeric_limits<double>::epsilon();
  double radius = options.initial_radius;
  int rejected = 0;  // steps rejected in a row at the current x
  problem.accept(x, 0);
  bool model_ready = false;
  for (;;) {
    if (report.gradient_norm <= target || report.gradient_norm == 0.0)
      return finish(true, "converged");
    if (report.iterations >= options.max_iterations) return finish(false, "iteration limit");

    // Step 1: B d = -g by preconditioned conjugate gradients, to the forcing tolerance, inside
    // the trust region.
    if (!model_ready) problem.prepare_model(x);
    model_ready = true;
    // Eisenstat & Walker's forcing sqrt(|g| / |g_0|), capped, and no tighter than the outer
    // tolerance needs (half of target / |g|): the last step does not over-solve.
    const double forcing = std::min(
        options.forcing, std::max(std::sqrt(report.gradient_norm / report.initial_gradient_norm),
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
        // No curvature along this direction: to the boundary along it (at first, along the
        // preconditioned steepest descent direction); with no boundary, keep what was reached.
        if (std::isfinite(radius))
          direction += boundary_step(direction, search, radius) * search;
        else if (i == 0)
          direction = z;
        break;
      }
      const double alpha = rz / curvature;
      if ((direction + alpha * search).norm() >= radius) {
        direction += boundary_step(direction, search, radius) * search;
        break;
      }
      direction += alpha * search;
      residual -= alpha * product;
      if (residual.norm() <= forcing * report.gradient_norm) break;
      z = preconditioned(problem, residual);
      const double rz_next = residual.dot(z);
      search = z + (rz_next / rz) * search;
      rz = rz_next;
    }
    if (!(gradient.dot(direction) < 0.0) || !direction.allFinite()) {
      direction = -preconditioned(problem, gradient);
      if (direction.norm() > radius) direction *= radius / direction.norm();
    }
    const double predicted =
        -(gradient.dot(direction) + 0.5 * direction.dot(problem.model_product(direction)));
    const double length = direction.norm();

    // Step 2: the step is taken when f drops by a tenth of the prediction (a drop below the
    // rounding of f counts as none); the radius follows the agreement of f and the model.
    trial = x + direction;
    const double trial_value = problem.evaluate(trial, &trial_gradient);
    ++report.evaluations;
    const double decrease = value - trial_value;
    const double ratio = predicted > 0.0 ? decrease / predicted : -1.0;
    const bool accepted = std::isfinite(trial_value) && decrease > -rounding * std::abs(value) &&
                          (ratio >= 0.1 || decrease >= 0.1 * predicted);
    if (!std::isfinite(trial_value) || ratio < 0.25)
      radius = 0.25 * length;
    else if (ratio > 0.75 && length >= 0.99 * radius)
      radius = 2.0 * radius;
    model_ready = false;
    if (!accepted) {
      if (++rejected >= options.max_line_search || !(radius > 0.0))
        return finish(false, "no step decreases f");
      // Back at x: the problem's model and preconditioner belong to its last evaluation.
      problem.evaluate(x, &gradient);
      ++report.evaluations;
      continue;
    }
    rejected = 0;
    x = trial;
    value = trial_value;
    gradient.swap(trial_gradient);
    report.value = value;
    report.gradient_norm = gradient.norm();
    ++report.iterations;
    problem.accept(x, report.iterations);
    if (monitor) monitor(report.iterations, value, report.gradient_norm, 1.0);
  }
}

}  // namespace shellspline::solve
