#include "solve/line_search.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace shellspline::solve {
namespace {

/// The minimiser of the cubic through (a, fa, ga) and (b, fb, gb), or NaN when it has none.
double cubic_minimiser(double a, double fa, double ga, double b, double fb, double gb) {
  const double d1 = ga + gb - 3.0 * (fa - fb) / (a - b);
  const double discriminant = d1 * d1 - ga * gb;
  if (!(discriminant >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
  const double d2 = std::copysign(std::sqrt(discriminant), b - a);
  return b - (b - a) * (gb + d2 - d1) / (gb - ga + 2.0 * d2);
}

}  // namespace

LineSearchResult wolfe_line_search(GradientProblem& problem, const LineSearchPoint& start,
                                   const Eigen::VectorXd& direction, double first_step,
                                   const GradientOptions& options) {
  LineSearchResult result;
  result.point = start;
  result.point.step = 0.0;
  const double f0 = start.value, slope0 = start.slope;
  const double c1 = options.armijo, c2 = options.curvature;
  // Hager & Zhang's noise level for the approximate conditions: values within it of f0 count
  // as no increase.
  const double noise = 1e-10 * std::abs(f0);

  const auto evaluate = [&](double step) {
    LineSearchPoint point;
    point.step = step;
    point.x = start.x + step * direction;
    point.gradient.resize(start.x.size());
    point.value = problem.evaluate(point.x, &point.gradient);
    ++result.evaluations;
    point.slope = std::isfinite(point.value) ? point.gradient.dot(direction)
                                             : std::numeric_limits<double>::quiet_NaN();
    if (std::isfinite(point.value) && point.value < result.point.value) result.point = point;
    return point;
  };
  const auto sufficient_decrease = [&](const LineSearchPoint& p) {
    return std::isfinite(p.value) && p.value <= f0 + c1 * p.step * slope0;
  };
  const auto curvature_holds = [&](const LineSearchPoint& p) {
    return std::isfinite(p.slope) && std::abs(p.slope) <= -c2 * slope0;
  };
  const auto approximately_wolfe = [&](const LineSearchPoint& p) {
    return std::isfinite(p.value) && p.value <= f0 + noise &&
           p.slope <= (2.0 * c1 - 1.0) * slope0 && p.slope >= c2 * slope0;
  };
  const auto accept = [&](const LineSearchPoint& p) {
    result.found = true;
    result.point = p;
    return result;
  };

  // Zoom into [lo, hi] (lo satisfies sufficient decrease and has the lower value; the
  // minimiser lies between them).
  const auto zoom = [&](LineSearchPoint lo, LineSearchPoint hi) {
    while (result.evaluations < options.max_line_search) {
      const double left = std::min(lo.step, hi.step), right = std::max(lo.step, hi.step);
      const double width = right - left;
      if (!(width > 1e-14 * right)) break;
      double step = std::isfinite(hi.value) && std::isfinite(hi.slope)
                        ? cubic_minimiser(lo.step, lo.value, lo.slope, hi.step, hi.value, hi.slope)
                        : std::numeric_limits<double>::quiet_NaN();
      if (!std::isfinite(step) || step < left + 0.1 * width || step > right - 0.1 * width)
        step = 0.5 * (lo.step + hi.step);
      const LineSearchPoint trial = evaluate(step);
      if (approximately_wolfe(trial)) return accept(trial);
      if (!sufficient_decrease(trial) || trial.value >= lo.value) {
        hi = trial;
        continue;
      }
      if (curvature_holds(trial)) return accept(trial);
      if (trial.slope * (hi.step - lo.step) >= 0.0) hi = lo;
      lo = trial;
    }
    return result;
  };

  // Bracketing: grow the step until the minimiser along the line is enclosed.
  LineSearchPoint previous = result.point;
  double step = first_step;
  while (result.evaluations < options.max_line_search) {
    const LineSearchPoint trial = evaluate(step);
    if (approximately_wolfe(trial)) return accept(trial);
    if (!sufficient_decrease(trial) || (previous.step > 0.0 && trial.value >= previous.value))
      return zoom(previous, trial);
    if (curvature_holds(trial)) return accept(trial);
    if (trial.slope >= 0.0) return zoom(trial, previous);
    previous = trial;
    step *= 4.0;
  }
  return result;
}

}  // namespace shellspline::solve
