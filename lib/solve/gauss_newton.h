#pragma once
/// \file
/// Damped Gauss-Newton (Levenberg-Marquardt with a trust-region style damping update, after
/// Nielsen 1999) for nonlinear least squares min |r(x)|^2. The problem supplies the energy, the
/// linearisation and an (approximate) solver for the damped normal equations, so that it can
/// reuse factorizations and precondition as it sees fit.

#include <Eigen/Core>

#include <functional>

namespace shellspline::solve {

/// The problem seen by solve_gauss_newton().
class LeastSquaresProblem {
 public:
  virtual ~LeastSquaresProblem() = default;
  /// |r(x)|^2, or +infinity where the residual is undefined (e.g. degenerate elements).
  virtual double energy(const Eigen::VectorXd& x) = 0;
  /// Linearises at x: keeps J(x), sets gradient = J^T r and returns |r(x)|^2.
  virtual double linearize(const Eigen::VectorXd& x, Eigen::VectorXd& gradient) = 0;
  /// The scale of J^T J (e.g. its mean diagonal) that damping is relative to.
  virtual double curvature_scale() const = 0;
  /// An energy this small is rounding noise: the residuals are zero to working precision.
  virtual double negligible_energy() const { return 0.0; }
  /// Solves (J^T J + damping I) step = rhs, approximately, for the last linearisation.
  /// \return |J step|^2 (the model's curvature along the step)
  virtual double solve_damped(double damping, const Eigen::VectorXd& rhs,
                              Eigen::VectorXd& step) = 0;
  /// The least t in (0, 1] at which the residuals jump along x + t step (x is the last
  /// linearisation), or 1: e.g. where a triangle turns over and its dihedral angles jump by pi.
  /// The linear model does not see such a jump; solve_gauss_newton stops short of it.
  virtual double fraction_before_jump(const Eigen::VectorXd& step) {
    static_cast<void>(step);
    return 1.0;
  }
};

/// One tried step of solve_gauss_newton(), for GaussNewtonOptions::on_step.
struct GaussNewtonStep {
  enum class Outcome {
    accepted,     ///< taken at full length (or shortened at an overshoot)
    backtracked,  ///< rejected at full length, taken shorter
    rejected,     ///< not taken: the damping grows
    stalled,      ///< the last of a run of short steps: the solver stops
  };
  int iteration = 0;        ///< 1, 2, ...: linear solves so far
  double damping = 0.0;     ///< relative to curvature_scale()
  double reach = 1.0;       ///< LeastSquaresProblem::fraction_before_jump() of the solved step
  double step = 0.0;        ///< max coordinate change of the tried step, over the step limit
  double energy = 0.0;      ///< before the step
  double new_energy = 0.0;  ///< after it (the energy kept when it was rejected)
  double gain = 0.0;        ///< actual over predicted decrease of the full tried step
  Outcome outcome = Outcome::accepted;
};

/// Options of solve_gauss_newton().
struct GaussNewtonOptions {
  /// Converged when an accepted step moves no coordinate by more than tolerance * length_scale,
  /// or when the last two accepted steps contract by a factor q < max_contraction and the
  /// remaining steps, estimated as a geometric series (last step * q / (1 - q)), are below it.
  /// Both only count while the damping is at most convergence_damping (relative to
  /// curvature_scale()): a heavily damped step is short because the model is not trusted; and
  /// neither counts for a step cut short before a jump (LeastSquaresProblem::
  /// fraction_before_jump).
  double step_tolerance = 1e-6;
  double length_scale = 1.0;
  double max_contraction = 0.5;
  double convergence_damping = 1e-4;
  /// The geometric tail counts only after a step that lowered the energy by at most this
  /// times itself.
  double convergence_gain = 1e-3;
  /// Stop, not converged, after this many consecutive steps below the tolerance that did not
  /// count as convergence (the damping kept them short).
  int stall_steps = 3;
  /// Stop, not converged, after this many consecutive accepted steps that each lowered the
  /// energy by less than stagnation_gain times itself without contracting (each at least
  /// max_contraction times as long as the one before), when even their least contraction
  /// would not bring the steps below the tolerance within max_iterations: the iterates crawl
  /// along a flat valley of the energy, or close in on a jump (a triangle squeezed flat), and
  /// at that rate the iterations left would end not converged (an elephant frame spent 34 of
  /// its 50 steps on 0.2% of its energy). 0: never.
  int stagnation_steps = 3;
  double stagnation_gain = 1e-4;
  /// The reach test looks at most this many steps ahead (0: as many as are left). Such a tail
  /// costs a step per 1e-4 of the energy it still gains: elephant frame 22 took 24 more steps
  /// (130 s) after the first three below 1e-4, for 0.06% of its energy.
  int stagnation_reach = 10;
  /// A rejected step is retried at 1/2, 1/4, ... of its length, up to this many times, before
  /// the damping grows. Each retry costs an energy evaluation instead of a linear solve; the
  /// first point that lowers the energy by at least backtrack_gain times the decrease the
  /// model predicts for it is accepted, and the damping stays. 0: damping only.
  int backtrack_steps = 3;
  double backtrack_gain = 0.1;
  /// An accepted step whose gain ratio is below this overshoots: the minimum of the parabola
  /// through the energies at both ends of the step and the slope at its start is tried as
  /// well (one energy evaluation), and the lower point is taken. 0: never.
  double line_search_gain = 0.5;
  /// Most linearisations (accepted or not).
  int max_iterations = 50;
  /// First damping, relative to curvature_scale(). It keeps the first steps near a marched
  /// start: 1e-12 saved 6-11% of the steps, but frames next to defective keyframes then settled
  /// in worse minima (docs/method-choices.md).
  double initial_damping = 1e-8;
  /// Damping stays within [min_damping, max_damping] times curvature_scale(); above the
  /// maximum the solver gives up.
  double min_damping = 1e-14;
  double max_damping = 1e12;
  /// Called after every tried step (diagnostics: lta-reconstruct --trace); empty: not.
  std::function<void(const GaussNewtonStep&)> on_step;
};

/// What solve_gauss_newton() did.
struct GaussNewtonReport {
  int iterations = 0;   ///< linear solves (one per tried step)
  int accepted = 0;     ///< accepted steps, backtracked ones included
  int backtracked = 0;  ///< steps accepted shortened, after their whole length was rejected
  double initial_energy = 0.0;
  double final_energy = 0.0;
  double last_step = 0.0;  ///< max coordinate change of the last tried step
  bool converged = false;
  bool stalled = false;  ///< stopped by stall_steps or stagnation_steps
};

/// Minimises |r(x)|^2 from x (updated in place to the best point found).
GaussNewtonReport solve_gauss_newton(LeastSquaresProblem& problem, Eigen::VectorXd& x,
                                     const GaussNewtonOptions& options);

}  // namespace shellspline::solve
