#pragma once
/// \file
/// The time-discrete spline energy of the paper (eq. 7) as a function of the free shells,
///     F_K = 4 K^3 sum_k W[s_k, s~_k] (+ sigma E_K,  E_K = K sum_k W[s_{k-1}, s_k]),
/// with s~_k the geodesic midpoint of s_{k-1} and s_{k+1} (eq. 8); its gradient by the adjoint
/// method (appendix, eqs. 13-17) and products with its exact Hessian (the reduced Hessian of the
/// Lagrangian). One warm-started midpoint Newton solve per term, all in parallel; the adjoint
/// systems and the midpoint derivatives reuse the factorization of the midpoint Hessian
/// A_k = W_,22[s_{k-1}, s~_k] + W_,11[s~_k, s_{k+1}] that the midpoint's Newton solve ends
/// with (docs/method-choices.md, "Nonlinear spline").

#include <Eigen/Core>
#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include <cstdint>
#include <memory>
#include <vector>

#include "shells/deformation_energy.h"
#include "solve/gradient_problem.h"

namespace shellspline::spline {

/// The frames of a discrete spline as the energy sees them.
struct SplineFrames {
  std::size_t count = 0;  ///< K + 1 frames s_0 .. s_K, or the period P (frame P is frame 0)
  bool periodic = false;
  std::vector<char> held;  ///< count flags: 1 where the shell is given (keyframes, Hermite ends)

  /// K, the number of time steps (tau = 1 / K).
  std::size_t steps() const { return periodic ? count : count - 1; }
};

/// Options of SplineEnergy, with the defaults of spline-solve.
struct SplineEnergyOptions {
  double sigma = 0.0;  ///< weight of the path energy E_K added to F_K (paper, section 5)
  /// Midpoint solves (Newton): converged at this gradient norm relative to the forces that
  /// balance at the midpoint (|W_,2[s_{k-1}, s~]| and |W_,1[s~, s_{k+1}]|; or to the initial
  /// gradient when larger). Tight, because F_K and its gradient inherit the midpoints' error to
  /// first order.
  double midpoint_tolerance = 1e-10;
  /// ... or, once a Newton step no longer halves the gradient (the rounding floor, about 2e-10
  /// of the forces for the 5k-vertex cactus), at this one.
  double midpoint_floor_tolerance = 1e-7;
  int midpoint_max_iterations = 50;  ///< Newton steps at most per midpoint solve
  /// Couple the frames in the preconditioner (SplineEnergy::midpoint_preconditioner); false:
  /// block Jacobi.
  bool couple_time = true;
  /// Warm start each midpoint from its last value moved by the first-order change
  /// d s~_k = -A_k^{-1} (W_,21[s_{k-1}, s~_k] ds_{k-1} + W_,12[s~_k, s_{k+1}] ds_{k+1})
  /// (one back-substitution with the factorization at the last midpoint).
  bool predict_midpoints = true;
};

/// Work counters of a SplineEnergy (summed over its evaluations).
struct SplineEnergyStatistics {
  int evaluations = 0;            ///< evaluate() calls
  int midpoint_solves = 0;        ///< Newton solves of midpoints
  int midpoint_iterations = 0;    ///< their Newton steps
  int midpoint_failures = 0;      ///< solves that did not converge (the point counted as +inf)
  double midpoint_seconds = 0.0;  ///< wall time of the midpoint solves, summed over threads
  double adjoint_seconds = 0.0;   ///< factorizations, couplings and adjoints, summed likewise
};

/// F_K (+ sigma E_K) over the free coordinates of the free shells, as a GradientProblem. The
/// unknowns are, frame by frame in frame order, the free coordinates of each free shell: all
/// but the fixed vertices' coordinates, or, without fixed vertices and for a rigid-motion
/// invariant energy, all but six coordinates that remove the shell's rigid motions (chosen on
/// the initial shells, geodesic/rigid_gauge.h). F_K is invariant under rigid motions of every
/// shell separately, so that slice loses nothing. Each midpoint lives on the slice chosen on
/// its own frame's initial shell (the same coordinates as that frame's unknowns).
class SplineEnergy final : public solve::GradientProblem {
 public:
  /// \param shells         the count shells of `frames`: the given ones and the initial guess
  /// \param fixed_vertices vertices held in every shell and midpoint (sorted), or none
  /// \throw Error (exit 3) for fixed vertices on a line; (exit 1) for inconsistent sizes or a
  ///        periodic spline of fewer than 3 frames.
  SplineEnergy(const shells::DeformationEnergy& energy, SplineFrames frames,
               std::vector<Eigen::VectorXd> shells, std::vector<std::uint32_t> fixed_vertices,
               const SplineEnergyOptions& options = {});
  ~SplineEnergy() override;

  const SplineFrames& frames() const { return frames_; }
  /// For every frame its free coordinates (empty for held frames).
  const std::vector<std::vector<int>>& free_coordinates() const { return free_; }
  /// Number of unknowns.
  Eigen::Index unknowns() const { return offset_.back(); }
  /// The unknowns of the current shells.
  Eigen::VectorXd free_values() const;
  /// Sets the free shells' free coordinates from `x`.
  void set_free_values(const Eigen::VectorXd& x);
  /// The shells (set by the last set_free_values or evaluate).
  const std::vector<Eigen::VectorXd>& shells() const { return shells_; }

  /// F_K + sigma E_K at `x`, with the gradient over the unknowns when `gradient` is not null;
  /// +inf when a midpoint solve fails. Moves the shells to `x`.
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) override;

  /// Frames that carry a term W[s_k, s~_k]: 1 .. K-1 (open) or all (periodic).
  const std::vector<std::size_t>& term_frames() const { return term_frame_; }
  /// The midpoints s~_k of the last evaluation, one per term.
  std::vector<Eigen::VectorXd> midpoints() const;
  /// W[s_k, s~_k] per term at the last evaluation.
  std::vector<double> term_energies() const;
  /// F_K at the last evaluation (without the sigma term).
  double spline_energy() const { return spline_energy_; }
  /// E_K of the current shells (computed on demand).
  double path_energy() const;

  /// z = M^{-1} r for the preconditioner built from the midpoint Hessians A_k = P_k^T L_k L_k^T
  /// P_k of the free shells' own terms (no factorization of its own). With one slice for all
  /// free shells and couple_time: M = B (T (x) I) B^T, B = blockdiag(P_k^T L_k), with the time
  /// operator T = 2 K^3 R^T R (+ sigma K / 2 D^T D), (R x)_k = (x_{k-1} + x_{k+1}) / 2 - x_k,
  /// (D x)_k = x_k - x_{k-1}: in the short-step limit (s~ -> (s_{k-1} + s_{k+1}) / 2, W ->
  /// (t - s)^T G (t - s) / 2, A_k ~ 2 G) the Hessian 4 K^3 R^T G R with the metric G congruence-
  /// transported frame to frame, exactly the Hessian for the Euclidean energy. Otherwise block
  /// Jacobi, M = blockdiag(3 K^3 A_k) (T's diagonal).
  /// \pre evaluate(x, gradient) succeeded last
  Eigen::VectorXd midpoint_preconditioner(const Eigen::VectorXd& r) const;

  /// Prepares hessian_product at the last evaluation with gradient: per term the Hessian
  /// blocks of W[s_k, s~_k], and the curvature of its midpoint constraint, p_k . D^3 (W[s_{k-1},
  /// .] + W[., s_{k+1}]), by central differences of W's Hessian blocks along the adjoint p_k
  /// (four Hessian evaluations per term); with sigma > 0 the path energy's Hessian blocks.
  void prepare_hessian();
  /// H v for the exact Hessian of F_K (+ sigma E_K) over the unknowns: the reduced Hessian
  /// Z^T (D^2 L) Z of the Lagrangian L = 4 K^3 sum_k (W[s_k, s~_k] + p_k . c_k) with c_k the
  /// midpoint equations and Z = (I, d s~ / d s) (two back-substitutions with A_k per term).
  /// Symmetric; indefinite away from a minimum.
  /// \pre evaluate(x, gradient) succeeded last and prepare_hessian() ran after it
  Eigen::VectorXd hessian_product(const Eigen::VectorXd& v) const;

  const SplineEnergyStatistics& statistics() const { return statistics_; }

 private:
  struct Term;
  bool solve_term(Term& term, bool want_gradient);
  /// Newton for the midpoint of `term` from `guess` on its slice; on success the midpoint and
  /// the (lower) Hessian A_k there, where Newton stopped.
  bool solve_midpoint(Term& term, const Eigen::VectorXd& guess, Eigen::VectorXd& midpoint,
                      Eigen::SparseMatrix<double>& hessian);
  /// The perturbation of every shell for unknowns `v` (zero on held frames and coordinates).
  std::vector<Eigen::VectorXd> shell_changes(const Eigen::VectorXd& v) const;
  /// The unknowns' part of per-shell vectors.
  Eigen::VectorXd gather(const std::vector<Eigen::VectorXd>& per_shell) const;
  /// The preconditioner's time operator T over the free frames.
  Eigen::MatrixXd time_operator() const;

  const shells::DeformationEnergy& energy_;
  SplineFrames frames_;
  std::vector<Eigen::VectorXd> shells_;
  std::vector<std::uint32_t> fixed_vertices_;
  SplineEnergyOptions options_;
  std::vector<std::vector<int>> free_;
  std::vector<Eigen::Index> offset_;  ///< start of each frame's unknowns (frame count + 1)
  std::vector<std::size_t> term_frame_;
  std::vector<std::unique_ptr<Term>> terms_;
  std::vector<int> term_at_frame_;               ///< index of the term of each frame, or -1
  std::vector<shells::EnergyEvaluation> steps_;  ///< sigma > 0: W[s_i, s_{i+1}] with Hessians
  std::vector<std::size_t> free_frames_;         ///< the frames with unknowns, in order
  Eigen::MatrixXd time_inverse_;  ///< T^{-1} for the time-coupled preconditioner, or empty
  double spline_energy_ = 0.0;
  SplineEnergyStatistics statistics_;
};

}  // namespace shellspline::spline
