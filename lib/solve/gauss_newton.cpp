#include "solve/gauss_newton.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace shellspline::solve {
namespace {

/// Moves x to the first of x + t step, t = 1/2, 1/4, ... (options.backtrack_steps of them),
/// whose energy is below `energy` by at least options.backtrack_gain times the model's
/// predicted decrease t slope - t^2 curvature. \return its energy, or +infinity (x unchanged)
double backtrack(LeastSquaresProblem& problem, Eigen::VectorXd& x, const Eigen::VectorXd& step,
                 double slope, double curvature, double energy, const GaussNewtonOptions& options,
                 Eigen::VectorXd& trial) {
  double t = 1.0;
  for (int k = 0; k < options.backtrack_steps; ++k) {
    t *= 0.5;
    trial = x + t * step;
    const double trial_energy = problem.energy(trial);
    const double predicted = t * slope - t * t * curvature;
    if (std::isfinite(trial_energy) &&
        energy - trial_energy >= options.backtrack_gain * predicted) {
      x.swap(trial);
      return trial_energy;
    }
  }
  return std::numeric_limits<double>::infinity();
}

}  // namespace

GaussNewtonReport solve_gauss_newton(LeastSquaresProblem& problem, Eigen::VectorXd& x,
                                     const GaussNewtonOptions& options) {
  GaussNewtonReport report;
  Eigen::VectorXd gradient, step, trial;
  double energy = problem.linearize(x, gradient);
  report.initial_energy = report.final_energy = energy;
  if (!std::isfinite(energy)) return report;
  const double step_limit = options.step_tolerance * options.length_scale;
  double scale = problem.curvature_scale();
  double damping = options.initial_damping * scale;
  double growth = 2.0;
  double previous_step = 0.0;  // last accepted step
  int short_steps = 0;         // consecutive tried steps below the tolerance
  while (report.iterations < options.max_iterations) {
    // Step 1: a shell that matches its targets (to rounding) is done.
    if (gradient.squaredNorm() == 0.0 || energy <= problem.negligible_energy()) {
      report.converged = true;
      break;
    }
    // Step 2: the damped Gauss-Newton step and the decrease its linear model predicts.
    double curvature = problem.solve_damped(damping, -gradient, step);
    ++report.iterations;
    // A step across a jump of the residuals goes half way to it instead. The model fails across
    // the jump at any damping: rejecting such steps and growing the damping, only to shrink it
    // after the next accepted step, kept the cactus K = 170 frames next to cactus8's collapsing
    // triangle at 285 steps (14 of them not converged); cut, 119 (6).
    const double reach = problem.fraction_before_jump(step);
    const bool cut_short = reach < 1.0;
    if (cut_short) {
      step *= 0.5 * reach;
      curvature *= 0.25 * reach * reach;
    }
    report.last_step = step.lpNorm<Eigen::Infinity>();
    const double predicted = -(2.0 * gradient.dot(step) + curvature);
    trial = x + step;
    const double trial_energy =
        predicted > 0.0 ? problem.energy(trial) : std::numeric_limits<double>::infinity();
    const double gain = (energy - trial_energy) / predicted;
    // A run of steps below the tolerance that the damping or a jump keeps short: the model
    // fails at any distance (e.g. a triangle on the verge of flipping); more iterations will
    // not help.
    short_steps = report.last_step <= step_limit ? short_steps + 1 : 0;
    if (short_steps >= options.stall_steps) {
      report.stalled = true;
      if (std::isfinite(trial_energy) && trial_energy <= energy && gain > 0.0) {
        x.swap(trial);
        ++report.accepted;
        report.final_energy = trial_energy;
      }
      break;
    }
    // Step 3: accept when the energy decreases; the gain ratio steers the damping.
    if (std::isfinite(trial_energy) && trial_energy <= energy && gain > 0.0) {
      x.swap(trial);
      ++report.accepted;
      report.final_energy = trial_energy;
      // Converged when this step was small, or when the contraction of the last two steps
      // says the steps still to come add up to less than the limit (geometric tail).
      const double contraction = previous_step > 0.0 ? report.last_step / previous_step : 1.0;
      previous_step = cut_short ? 0.0 : report.last_step;  // a cut step shows no contraction
      if (!cut_short && damping <= options.convergence_damping * scale &&
          (report.last_step <= step_limit ||
           (contraction < options.max_contraction &&
            report.last_step * contraction / (1.0 - contraction) <= step_limit))) {
        report.converged = true;
        break;
      }
      energy = problem.linearize(x, gradient);
      scale = problem.curvature_scale();
      // A step cut short says nothing about the model's reach: the damping stays.
      if (!cut_short)
        damping = std::max(damping * std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * gain - 1.0, 3)),
                           options.min_damping * scale);
      growth = 2.0;
    } else {
      // A rejected step whose predicted gain is lost in rounding: the minimum is reached.
      if (!cut_short && std::isfinite(trial_energy) && predicted <= 1e-13 * energy) {
        report.converged = true;
        break;
      }
      // Step 4: a shorter step along the rejected one, before the damping grows. Growing it
      // from a small value takes several rejected linear solves before the step shortens at
      // all, and it turns the step towards the gradient, which in the soft bending directions
      // of a frame with large residuals made for tails of twenty steps or more.
      if (predicted > 0.0) {
        const double slope = -2.0 * gradient.dot(step);
        const double shorter =
            backtrack(problem, x, step, slope, curvature, energy, options, trial);
        if (std::isfinite(shorter)) {
          ++report.accepted;
          ++report.backtracked;
          report.final_energy = shorter;
          previous_step = 0.0;  // a shortened step shows no contraction
          energy = problem.linearize(x, gradient);
          scale = problem.curvature_scale();
          growth = 2.0;
          continue;
        }
      }
      damping = std::max(damping * growth, options.initial_damping * scale);
      growth *= 2.0;
      if (damping > options.max_damping * scale) break;
    }
  }
  return report;
}

}  // namespace shellspline::solve
