#include "solve/gradient_descent.h"

#include <cmath>
#include <limits>

namespace shellspline::solve {

GradientReport minimize_gradient_descent(GradientProblem& problem, Eigen::VectorXd& x,
                                         const GradientOptions& options,
                                         const GradientMonitor& monitor) {
  GradientReport report;
  Eigen::VectorXd gradient, trial_gradient(x.size()), trial;
  double value = 0.0;
  const double target = start_minimization(problem, x, options, value, gradient, report);
  const auto finish = [&](bool converged, const char* reason) {
    report.converged = converged;
    report.stop_reason = reason;
    return report;
  };
  if (target < 0.0) return finish(false, "the starting point is not admissible");
  problem.accept(x, 0);
  double step = options.initial_step;
  for (;;) {
    if (report.gradient_norm <= target || report.gradient_norm == 0.0)
      return finish(true, "converged");
    if (report.iterations >= options.max_iterations) return finish(false, "iteration limit");
    // Armijo backtracking from the step that worked last time, grown; a decrease below the
    // rounding of f counts as none.
    const double slope = -gradient.squaredNorm();
    const double rounding = 16.0 * std::numeric_limits<double>::epsilon() * std::abs(value);
    bool accepted = false;
    double trial_value = value;
    for (int attempt = 0; attempt < options.max_line_search; ++attempt) {
      trial = x - step * gradient;
      trial_value = problem.evaluate(trial, &trial_gradient);
      ++report.evaluations;
      if (std::isfinite(trial_value) &&
          trial_value <= value + options.armijo * step * slope + rounding) {
        accepted = true;
        break;
      }
      step *= 0.5;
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
    step *= options.step_growth;
  }
}

}  // namespace shellspline::solve
