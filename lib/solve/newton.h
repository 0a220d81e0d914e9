#pragma once
/// \file
/// Newton's method with a sparse Hessian, for smooth minimisation in R^n: the Hessian's
/// pattern is analysed once (SparseCholesky), indefinite Hessians get an increasing multiple of
/// the identity until the Cholesky factorization succeeds (Nocedal & Wright, Algorithm 3.3),
/// and an Armijo backtracking line search keeps every step a descent step.

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "solve/block_cg.h"
#include "solve/sparse_cholesky.h"

namespace shellspline::solve {

/// A function to minimise: its value and, at once, its gradient and Hessian.
class NewtonProblem {
 public:
  virtual ~NewtonProblem() = default;
  /// f(x); +inf or NaN where f is undefined (the line search then shortens the step).
  virtual double value(const Eigen::VectorXd& x) = 0;
  /// f(x), its gradient and the lower triangle of its Hessian. The Hessian must have the
  /// same pattern at every call (its values may be zero).
  virtual double derivatives(const Eigen::VectorXd& x, Eigen::VectorXd& gradient,
                             Eigen::SparseMatrix<double>& hessian_lower) = 0;
  /// A size of the gradient's parts at the last derivatives() call that is not small at a
  /// solution (e.g. the norms of the forces that balance there); 0 if none. Newton stops at
  /// tolerance * max(|initial gradient|, this at the start), so that a start at the solution
  /// counts as converged instead of chasing rounding.
  virtual double gradient_scale() const { return 0.0; }
  /// Starts of the Hessian's diagonal blocks (0 .. n), for the block preconditioner of
  /// NewtonOptions::linear_solver = block_cg; empty: one block.
  virtual std::vector<Eigen::Index> hessian_blocks() const { return {}; }
};

/// How Newton solves H d = -g.
enum class NewtonLinearSolver {
  automatic,  ///< direct for at most `direct_block_limit` blocks, else block_cg
  direct,     ///< sparse Cholesky of the whole Hessian
  block_cg,   ///< conjugate gradients, preconditioned by Cholesky factors of the diagonal blocks
};

/// Options of NewtonSolver::minimize, with the defaults the tools use.
struct NewtonOptions {
  double tolerance = 1e-8;     ///< converged when |gradient| <= tolerance * |initial gradient|
                               ///< (or tolerance * NewtonProblem::gradient_scale() if larger)
  int max_iterations = 200;    ///< Newton steps at most
  double armijo = 1e-4;        ///< sufficient-decrease constant of the line search
  int max_backtracks = 40;     ///< step halvings at most per line search
  double first_shift = 1e-4;   ///< first nonzero diagonal shift, relative to the mean |H_ii|
  double shift_growth = 10.0;  ///< factor between shifts tried within one step
  double shift_decay = 100.0;  ///< the next step starts from the last shift divided by this
  NewtonLinearSolver linear_solver = NewtonLinearSolver::automatic;
  std::size_t direct_block_limit = 1;  ///< automatic: direct for at most this many blocks
  int max_cg_iterations = 1000;        ///< block_cg: iterations at most per Newton step
};

/// What a minimisation reached.
struct NewtonReport {
  bool converged = false;
  int iterations = 0;      ///< Newton steps taken
  int factorizations = 0;  ///< numeric Cholesky factorizations (including failed ones)
  int cg_iterations = 0;   ///< block_cg: conjugate-gradient iterations in all
  double value = 0.0;      ///< f at the final x
  double initial_gradient_norm = 0.0;
  double gradient_norm = 0.0;       ///< |gradient| at the final x
  std::string stop_reason;          ///< "converged", "iteration limit", "line search failed", ...
  double derivative_seconds = 0.0;  ///< wall time in NewtonProblem::derivatives
  double factorization_seconds = 0.0;  ///< wall time in Cholesky factorizations and solves
  double line_search_seconds = 0.0;    ///< wall time in NewtonProblem::value
};

/// Called after every Newton step: iteration, f, |gradient|, diagonal shift used, step length.
using NewtonMonitor = std::function<void(int, double, double, double, double)>;

/// Newton's method that keeps its symbolic factorization between minimisations of problems
/// with one Hessian pattern (e.g. the nonlinear solves of an outer iteration).
class NewtonSolver {
 public:
  /// Minimises from x (overwritten with the final iterate, the best one reached).
  NewtonReport minimize(NewtonProblem& problem, Eigen::VectorXd& x,
                        const NewtonOptions& options = {}, const NewtonMonitor& monitor = {});

  /// Factorizes `hessian_lower` (a Hessian of the problem's pattern) without shift, for solves
  /// with the Hessian at a solution. \return false when it is not positive definite.
  bool factorize(const Eigen::SparseMatrix<double>& hessian_lower);
  /// Solves with the last successful factorization.
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs) const { return cholesky_.solve(rhs); }

 private:
  bool factorize_shifted(const Eigen::SparseMatrix<double>& hessian_lower, double shift);
  /// The Newton direction for H + shift I; false when that matrix is not positive definite.
  bool newton_direction(const Eigen::SparseMatrix<double>& hessian_lower, double shift,
                        const Eigen::VectorXd& gradient, double forcing, bool use_cg,
                        Eigen::VectorXd& step, NewtonReport& report);
  SparseCholesky cholesky_;
  Eigen::Index analysed_size_ = -1;
  Eigen::Index analysed_nonzeros_ = -1;
  int factorizations_ = 0;
  std::unique_ptr<BlockJacobiCG> block_cg_;
  const NewtonOptions* options_ = nullptr;
};

}  // namespace shellspline::solve
