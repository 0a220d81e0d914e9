#include "solve/gradient_problem.h"

#include <algorithm>
#include <cmath>

namespace shellspline::solve {

double start_minimization(GradientProblem& problem, const Eigen::VectorXd& x,
                          const GradientOptions& options, double& value, Eigen::VectorXd& gradient,
                          GradientReport& report) {
  gradient.resize(x.size());
  value = problem.evaluate(x, &gradient);
  report.evaluations = 1;
  report.value = value;
  report.initial_gradient_norm = report.gradient_norm = gradient.norm();
  if (!std::isfinite(value) || !std::isfinite(report.gradient_norm)) return -1.0;
  return std::max(options.tolerance * report.initial_gradient_norm, options.absolute_tolerance);
}

}  // namespace shellspline::solve
