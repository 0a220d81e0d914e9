#include "solve/gauss_newton.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace shellspline::solve {
namespace {

/// The decrease of the linear model along t step: t slope - t^2 curvature, with slope =
/// -2 gradient.step and curvature = |J step|^2.
double model_decrease(double t, double slope, double curvature) {
  return t * slope - t * t * curvature;
}

/// Sets `trial` to the first of x + t step, t = 1/2, 1/4, ... (options.backtrack_steps of
/// them), whose energy is below `energy` by at least options.backtrack_gain times the model's
/// decrease for it. \return its energy, or +infinity when none is
double backtrack(LeastSquaresProblem& problem, const Eigen::VectorXd& x,
                 const Eigen::VectorXd& step, double slope, double curvature, double energy,
                 const GaussNewtonOptions& options, Eigen::VectorXd& trial) {
  double t = 1.0;
  for (int k = 0; k < options.backtrack_steps; ++k) {
    t *= 0.5;
    trial = x + t * step;
    const double trial_energy = problem.energy(trial);
    if (std::isfinite(trial_energy) &&
        energy - trial_energy >= options.backtrack_gain * model_decrease(t, slope, curvature))
      return trial_energy;
  }
  return std::numeric_limits<double>::infinity();
}

/// For an accepted step that overshoots: the minimiser t of the parabola through the energy at
/// x (value `energy`, slope -slope) and at x + step (`step_energy`). When 0 < t < 1 and x + t
/// step is lower still, `trial` becomes that point. \return the fraction taken (t or 1)
double shorten_overshoot(LeastSquaresProblem& problem, const Eigen::VectorXd& x,
                         const Eigen::VectorXd& step, double slope, double energy,
                         double& step_energy, Eigen::VectorXd& trial, Eigen::VectorXd& scratch) {
  const double bend = step_energy - energy + slope;  // E(t) ~ energy - slope t + bend t^2
  if (!(bend > 0.0)) return 1.0;
  const double t = slope / (2.0 * bend);
  if (!(t > 0.0 && t < 1.0)) return 1.0;
  scratch = x + t * step;
  const double shorter_energy = problem.energy(scratch);
  if (!(shorter_energy < step_energy)) return 1.0;
  trial.swap(scratch);
  step_energy = shorter_energy;
  return t;
}

}  // namespace

GaussNewtonReport solve_gauss_newton(LeastSquaresProblem& problem, Eigen::VectorXd& x,
                                     const GaussNewtonOptions& options) {
  GaussNewtonReport report;
  Eigen::VectorXd gradient, step, trial, scratch;
  double energy = problem.linearize(x, gradient);
  report.initial_energy = report.final_energy = energy;
  if (!std::isfinite(energy)) return report;
  const double step_limit = options.step_tolerance * options.length_scale;
  double scale = problem.curvature_scale();
  double damping = options.initial_damping * scale;
  double growth = 2.0;
  double previous_step = 0.0;  // last accepted step
  int short_steps = 0;         // consecutive tried steps below the tolerance
  int stagnant_steps = 0;      // consecutive accepted steps that neither gained nor contracted
  double fastest_contraction = 1.0;  // the least contraction among them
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
    const double slope = -2.0 * gradient.dot(step);
    const double predicted = slope - curvature;
    trial = x + step;
    const double trial_energy =
        predicted > 0.0 ? problem.energy(trial) : std::numeric_limits<double>::infinity();
    const double gain = (energy - trial_energy) / predicted;
    const bool lowers = std::isfinite(trial_energy) && trial_energy <= energy && gain > 0.0;
    const auto tell = [&](GaussNewtonStep::Outcome outcome, double new_energy) {
      if (!options.on_step) return;
      GaussNewtonStep told;
      told.iteration = report.iterations;
      told.damping = damping / scale;
      told.reach = reach;
      told.step = report.last_step / step_limit;
      told.energy = energy;
      told.new_energy = new_energy;
      told.gain = gain;
      told.outcome = outcome;
      options.on_step(told);
    };
    // A run of steps below the tolerance that the damping or a jump keeps short: the model
    // fails at any distance (e.g. a triangle on the verge of flipping); more iterations will
    // not help.
    short_steps = report.last_step <= step_limit ? short_steps + 1 : 0;
    if (short_steps >= options.stall_steps) {
      report.stalled = true;
      if (lowers) {
        x.swap(trial);
        ++report.accepted;
        report.final_energy = trial_energy;
      }
      tell(GaussNewtonStep::Outcome::stalled, report.final_energy);
      break;
    }
    // A rejected step whose predicted gain is lost in rounding: the minimum is reached.
    if (!lowers && !cut_short && std::isfinite(trial_energy) && predicted <= 1e-13 * energy) {
      tell(GaussNewtonStep::Outcome::rejected, energy);
      report.converged = true;
      break;
    }
    // Step 3: the point to move to.
    // - A step that gains less than line_search_gain of the predicted decrease overshoots: in
    //   frames with large residuals the term of the Hessian that Gauss-Newton leaves out
    //   stiffens the energy along the step. Undamped steps of gain 0.2 each went 1.8 times too
    //   far and converged at a rate of 0.8 (24 steps for cactus (170, .05) frame 68; 11 with
    //   this). The damping then follows the step taken.
    // - A rejected step is tried shorter before the damping grows. Growing it from a small
    //   value takes several rejected linear solves before the step shortens at all, and it
    //   turns the step towards the gradient, which in the soft bending directions of a frame
    //   with large residuals made for tails of twenty steps or more.
    double taken_energy = trial_energy;
    double taken_gain = gain;
    bool backtracked = false;
    if (lowers) {
      if (gain < options.line_search_gain) {
        const double t =
            shorten_overshoot(problem, x, step, slope, energy, taken_energy, trial, scratch);
        if (t < 1.0) taken_gain = (energy - taken_energy) / model_decrease(t, slope, curvature);
      }
    } else if (predicted > 0.0) {
      taken_energy = backtrack(problem, x, step, slope, curvature, energy, options, trial);
      backtracked = std::isfinite(taken_energy);
    }
    if (!lowers && !backtracked) {
      tell(GaussNewtonStep::Outcome::rejected, energy);
      damping = std::max(damping * growth, options.initial_damping * scale);
      growth *= 2.0;
      if (damping > options.max_damping * scale) break;
      continue;
    }
    // Step 4: accept; the gain ratio steers the damping. A step whose length was chosen, not
    // solved for (cut short of a jump, or backtracked), says nothing about the model's reach
    // and shows no contraction: the damping stays and it does not count towards convergence.
    const bool chosen_length = cut_short || backtracked;
    x.swap(trial);
    ++report.accepted;
    if (backtracked) ++report.backtracked;
    report.final_energy = taken_energy;
    tell(backtracked ? GaussNewtonStep::Outcome::backtracked : GaussNewtonStep::Outcome::accepted,
         taken_energy);
    // Converged when this step was small, or when the contraction of the last two steps
    // says the steps still to come add up to less than the limit (geometric tail).
    const double contraction = previous_step > 0.0 ? report.last_step / previous_step : 1.0;
    previous_step = chosen_length ? 0.0 : report.last_step;
    // The tail estimate needs a step that gained little: a CG solve stopped early leaves a
    // step short for its gain, and two such steps look like contraction (elephant frame 2
    // "converged" at 1.19 times the energy its minimum has, after a step that gained 17%).
    const bool small_gain = energy - taken_energy <= options.convergence_gain * energy;
    if (!chosen_length && damping <= options.convergence_damping * scale &&
        (report.last_step <= step_limit ||
         (contraction < options.max_contraction && small_gain &&
          report.last_step * contraction / (1.0 - contraction) <= step_limit))) {
      report.converged = true;
      break;
    }
    // A run of steps that gain next to nothing and contract slowly, at a rate that even at its
    // fastest would not bring the steps below the limit within the iterations left, or within
    // stagnation_reach of them.
    const bool stagnant = energy - taken_energy < options.stagnation_gain * energy &&
                          contraction >= options.max_contraction;
    stagnant_steps = stagnant ? stagnant_steps + 1 : 0;
    fastest_contraction =
        stagnant_steps == 1 ? contraction : std::min(fastest_contraction, contraction);
    if (options.stagnation_steps > 0 && stagnant_steps >= options.stagnation_steps) {
      const int steps_ahead = std::min(
          options.max_iterations - report.iterations,
          options.stagnation_reach > 0 ? options.stagnation_reach : options.max_iterations);
      const double reachable_step =
          report.last_step * std::pow(std::min(fastest_contraction, 1.0), steps_ahead);
      if (reachable_step > step_limit) {
        report.stalled = true;
        break;
      }
    }
    energy = problem.linearize(x, gradient);
    scale = problem.curvature_scale();
    if (!chosen_length)
      damping = std::max(damping * std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * taken_gain - 1.0, 3)),
                         options.min_damping * scale);
    growth = 2.0;
  }
  return report;
}

}  // namespace shellspline::solve
