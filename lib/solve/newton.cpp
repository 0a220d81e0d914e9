#include "solve/newton.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "common/clock.h"

namespace shellspline::solve {
namespace {

/// Adds the wall time of action() to `seconds` and returns its result.
template <typename Action>
auto timed(double& seconds, Action&& action) {
  const auto start = std::chrono::steady_clock::now();
  auto result = action();
  seconds += seconds_since(start);
  return result;
}

}  // namespace

bool NewtonSolver::factorize_shifted(const Eigen::SparseMatrix<double>& hessian_lower,
                                     double shift) {
  if (hessian_lower.rows() != analysed_size_ || hessian_lower.nonZeros() != analysed_nonzeros_) {
    cholesky_.analyze(hessian_lower);
    analysed_size_ = hessian_lower.rows();
    analysed_nonzeros_ = hessian_lower.nonZeros();
  }
  ++factorizations_;
  return cholesky_.factorize(hessian_lower, shift);
}

bool NewtonSolver::newton_direction(const Eigen::SparseMatrix<double>& hessian_lower, double shift,
                                    const Eigen::VectorXd& gradient, double forcing, bool use_cg,
                                    Eigen::VectorXd& step, NewtonReport& report) {
  if (!use_cg) {
    if (!timed(report.factorization_seconds,
               [&] { return factorize_shifted(hessian_lower, shift); }))
      return false;
    step = timed(report.factorization_seconds,
                 [&] { return Eigen::VectorXd(-cholesky_.solve(gradient)); });
    return true;
  }
  ++factorizations_;
  if (!timed(report.factorization_seconds,
             [&] { return block_cg_->factorize(hessian_lower, shift); }))
    return false;
  int iterations = 0;
  const bool solved = timed(report.factorization_seconds, [&] {
    return block_cg_->solve(hessian_lower, shift, -gradient, forcing, options_->max_cg_iterations,
                            step, iterations);
  });
  report.cg_iterations += iterations;
  return solved;
}

bool NewtonSolver::factorize(const Eigen::SparseMatrix<double>& hessian_lower) {
  return factorize_shifted(hessian_lower, 0.0);
}

NewtonReport NewtonSolver::minimize(NewtonProblem& problem, Eigen::VectorXd& x,
                                    const NewtonOptions& options, const NewtonMonitor& monitor) {
  NewtonReport report;
  factorizations_ = 0;
  Eigen::VectorXd gradient;
  Eigen::SparseMatrix<double> hessian;
  double value =
      timed(report.derivative_seconds, [&] { return problem.derivatives(x, gradient, hessian); });
  report.initial_gradient_norm = report.gradient_norm = gradient.norm();
  report.value = value;
  const auto finish = [&](bool converged, const char* reason) {
    report.converged = converged;
    report.stop_reason = reason;
    report.factorizations = factorizations_;
    return report;
  };
  if (!std::isfinite(value) || !std::isfinite(report.gradient_norm))
    return finish(false, "the starting point is not admissible");
  const double target =
      options.tolerance * std::max(report.initial_gradient_norm, problem.gradient_scale());
  const double rounding = 16.0 * std::numeric_limits<double>::epsilon();
  double previous_shift = 0.0;
  Eigen::VectorXd step, trial;
  // The linear solver: block-preconditioned CG for many blocks (long paths), else direct.
  std::vector<Eigen::Index> blocks = problem.hessian_blocks();
  if (blocks.empty()) blocks = {0, hessian.rows()};
  const bool use_cg = options.linear_solver == NewtonLinearSolver::block_cg ||
                      (options.linear_solver == NewtonLinearSolver::automatic &&
                       blocks.size() - 1 > options.direct_block_limit);
  options_ = &options;
  if (use_cg && !block_cg_) block_cg_ = std::make_unique<BlockJacobiCG>(hessian, blocks);
  for (;;) {
    if (report.gradient_norm <= target || report.gradient_norm == 0.0)
      return finish(true, "converged");
    if (report.iterations >= options.max_iterations) return finish(false, "iteration limit");

    // Step 1: the smallest shift (starting from a tenth of the last one) that makes the
    // Hessian positive definite, with a descent direction; grow it if the line search fails.
    double diagonal_scale = 0.0;
    for (Eigen::Index c = 0; c < hessian.outerSize(); ++c)
      for (Eigen::SparseMatrix<double>::InnerIterator it(hessian, c); it; ++it)
        if (it.row() == it.col()) diagonal_scale += std::abs(it.value());
    diagonal_scale =
        diagonal_scale > 0.0 ? diagonal_scale / static_cast<double>(hessian.rows()) : 1.0;
    const double smallest_shift = options.first_shift * diagonal_scale;
    double shift = previous_shift / options.shift_decay;
    if (shift < smallest_shift) shift = 0.0;
    bool accepted = false;
    double step_length = 1.0;
    double trial_value = value;
    for (int attempt = 0; attempt < 60 && !accepted; ++attempt) {
      // Inexact Newton (Eisenstat-Walker): solve more accurately as the gradient shrinks.
      const double forcing =
          std::min(0.1, std::sqrt(report.gradient_norm / report.initial_gradient_norm));
      if (!newton_direction(hessian, shift, gradient, forcing, use_cg, step, report)) {
        shift = shift == 0.0 ? smallest_shift : shift * options.shift_growth;
        continue;
      }
      const double slope = gradient.dot(step);
      if (!(slope < 0.0) || !step.allFinite()) {
        shift = shift == 0.0 ? smallest_shift : shift * options.shift_growth;
        continue;
      }
      // Step 2: Armijo backtracking; a decrease below rounding of f counts as none.
      step_length = 1.0;
      for (int backtrack = 0; backtrack <= options.max_backtracks; ++backtrack) {
        trial = x + step_length * step;
        trial_value = timed(report.line_search_seconds, [&] { return problem.value(trial); });
        if (std::isfinite(trial_value) && trial_value <= value +
                                                             options.armijo * step_length * slope +
                                                             rounding * std::abs(value)) {
          accepted = true;
          break;
        }
        step_length *= 0.5;
      }
      if (!accepted)
        shift = std::max(shift * options.shift_growth * options.shift_growth, smallest_shift);
    }
    if (!accepted) return finish(false, "line search failed");
    previous_shift = shift;

    // Step 3: move and take the new derivatives.
    x = trial;
    value =
        timed(report.derivative_seconds, [&] { return problem.derivatives(x, gradient, hessian); });
    report.value = value;
    report.gradient_norm = gradient.norm();
    ++report.iterations;
    if (monitor) monitor(report.iterations, value, report.gradient_norm, shift, step_length);
    if (!std::isfinite(report.gradient_norm)) return finish(false, "the gradient is not finite");
  }
}

}  // namespace shellspline::solve
