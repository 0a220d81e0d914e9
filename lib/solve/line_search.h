#pragma once
/// \file
/// A line search for the strong Wolfe conditions (Nocedal & Wright, Algorithms 3.5 and 3.6:
/// bracketing, then zoom by safeguarded cubic interpolation) that also accepts the approximate
/// Wolfe conditions of Hager & Zhang (2005) near a minimum, where the decrease of f is lost in
/// the rounding (or solver noise) of its values but its slope is still reliable.

#include <Eigen/Core>

#include "solve/gradient_problem.h"

namespace shellspline::solve {

/// A point on the search line x + step d.
struct LineSearchPoint {
  double step = 0.0;
  double value = 0.0;
  double slope = 0.0;  ///< gradient . d
  Eigen::VectorXd x;
  Eigen::VectorXd gradient;
};

/// What wolfe_line_search found.
struct LineSearchResult {
  bool found = false;     ///< the point satisfies the (approximate) Wolfe conditions
  LineSearchPoint point;  ///< the accepted point, or the best one evaluated when !found
  int evaluations = 0;
};

/// Searches along `direction` from `start` (value, gradient, slope < 0; its step field is
/// ignored: the search starts at step 0).
/// \param first_step the first step length tried (1 for quasi-Newton directions)
/// \param options    armijo (c1), curvature (c2) and max_line_search are used
LineSearchResult wolfe_line_search(GradientProblem& problem, const LineSearchPoint& start,
                                   const Eigen::VectorXd& direction, double first_step,
                                   const GradientOptions& options);

}  // namespace shellspline::solve
