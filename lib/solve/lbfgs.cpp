#include "solve/lbfgs.h"

#include <cmath>
#include <deque>
#include <limits>

#include "solve/line_search.h"

namespace shellspline::solve {
namespace {

/// The correction pairs s_i = x_{i+1} - x_i, y_i = g_{i+1} - g_i, newest last.
struct Memory {
  std::deque<Eigen::VectorXd> s, y;
  std::deque<double> rho;  ///< 1 / (y_i . s_i)

  void push(Eigen::VectorXd step, Eigen::VectorXd change, std::size_t capacity) {
    const double curvature = change.dot(step);
    // Pairs without (numerically) positive curvature would break positive definiteness.
    if (!(curvature > 1e-12 * step.norm() * change.norm())) return;
    s.push_back(std::move(step));
    y.push_back(std::move(change));
    rho.push_back(1.0 / curvature);
    while (s.size() > capacity) {
      s.pop_front();
      y.pop_front();
      rho.pop_front();
    }
  }
  void clear() {
    s.clear();
    y.clear();
    rho.clear();
  }
};

/// z = H0 r: the preconditioner (or the identity) scaled by gamma.
Eigen::VectorXd initial_inverse(GradientProblem& problem, const Eigen::VectorXd& r,
                                const Memory& memory, bool& preconditioned) {
  Eigen::VectorXd z;
  preconditioned = problem.precondition(r, z);
  if (!preconditioned) z = r;
  if (memory.s.empty()) return z;
  const Eigen::VectorXd& y = memory.y.back();
  Eigen::VectorXd my;
  if (!preconditioned || !problem.precondition(y, my)) my = y;
  const double denominator = y.dot(my);
  const double gamma = denominator > 0.0 ? memory.s.back().dot(y) / denominator : 1.0;
  return gamma * z;
}

/// The two-loop recursion: -H g.
Eigen::VectorXd lbfgs_direction(GradientProblem& problem, const Eigen::VectorXd& gradient,
                                const Memory& memory, bool& preconditioned) {
  Eigen::VectorXd q = gradient;
  const std::size_t m = memory.s.size();
  std::vector<double> alpha(m);
  for (std::size_t i = m; i-- > 0;) {
    alpha[i] = memory.rho[i] * memory.s[i].dot(q);
    q -= alpha[i] * memory.y[i];
  }
  Eigen::VectorXd r = initial_inverse(problem, q, memory, preconditioned);
  for (std::size_t i = 0; i < m; ++i) {
    const double beta = memory.rho[i] * memory.y[i].dot(r);
    r += (alpha[i] - beta) * memory.s[i];
  }
  return -r;
}

}  // namespace

GradientReport minimize_lbfgs(GradientProblem& problem, Eigen::VectorXd& x,
                              const GradientOptions& options, const GradientMonitor& monitor) {
  GradientReport report;
  LineSearchPoint current;
  current.x = x;
  const double target =
      start_minimization(problem, current.x, options, current.value, current.gradient, report);
  const auto finish = [&](bool converged, const char* reason) {
    x = current.x;
    report.converged = converged;
    report.stop_reason = reason;
    return report;
  };
  if (target < 0.0) return finish(false, "the starting point is not admissible");
  problem.accept(current.x, 0);
  Memory memory;
  for (;;) {
    if (report.gradient_norm <= target || report.gradient_norm == 0.0)
      return finish(true, "converged");
    if (report.iterations >= options.max_iterations) return finish(false, "iteration limit");

    // Step 1: the quasi-Newton direction; without memory (or when it is no descent direction)
    // the preconditioned gradient.
    LineSearchResult search;
    for (int attempt = 0; attempt < 2; ++attempt) {
      if (attempt == 1) memory.clear();
      bool preconditioned = false;
      Eigen::VectorXd direction =
          lbfgs_direction(problem, current.gradient, memory, preconditioned);
      current.slope = current.gradient.dot(direction);
      if (!(current.slope < 0.0) || !direction.allFinite()) {
        if (memory.s.empty()) {
          direction = -current.gradient;
          current.slope = -current.gradient.squaredNorm();
          preconditioned = false;
        } else {
          continue;
        }
      }
      const double first_step = memory.s.empty() && !preconditioned ? 1.0 / direction.norm() : 1.0;
      // Step 2: the line search.
      search = wolfe_line_search(problem, current, direction, first_step, options);
      report.evaluations += search.evaluations;
      if (search.found) break;
      if (memory.s.empty()) break;
    }
    if (!search.found) {
      // Keep the best point the line search saw, if it decreased f.
      if (search.point.value < current.value && search.point.gradient.size() == x.size()) {
        current = search.point;
        report.value = current.value;
        report.gradient_norm = current.gradient.norm();
      }
      return finish(false, "line search failed");
    }

    // Step 3: the new correction pair and the new iterate.
    memory.push(search.point.x - current.x, search.point.gradient - current.gradient,
                static_cast<std::size_t>(options.memory));
    const double step = search.point.step;
    current = std::move(search.point);
    report.value = current.value;
    report.gradient_norm = current.gradient.norm();
    ++report.iterations;
    problem.accept(current.x, report.iterations);
    if (monitor) monitor(report.iterations, report.value, report.gradient_norm, step);
    if (!std::isfinite(report.gradient_norm)) return finish(false, "the gradient is not finite");
  }
}

}  // namespace shellspline::solve
