#pragma once
/// \file
/// Sparse Cholesky factorization (CHOLMOD, supernodal) that analyses a sparsity pattern once
/// and refactorizes numerically as often as the values change: the solvers' workhorse.

#include <Eigen/Sparse>

#include <memory>

namespace shellspline::solve {

/// Factorizes symmetric positive-definite matrices that share one sparsity pattern.
/// Only the lower triangle of the matrices is read.
class SparseCholesky {
 public:
  SparseCholesky();
  ~SparseCholesky();
  SparseCholesky(SparseCholesky&&) noexcept;
  SparseCholesky& operator=(SparseCholesky&&) noexcept;

  /// Symbolic analysis (fill-reducing ordering, elimination tree) of `matrix`'s pattern.
  void analyze(const Eigen::SparseMatrix<double>& matrix);
  /// True once analyze() has run.
  bool analyzed() const;

  /// Numeric factorization of `matrix` + shift * I, which must have the analysed pattern.
  /// \return false when the matrix is not (numerically) positive definite.
  bool factorize(const Eigen::SparseMatrix<double>& matrix, double shift = 0.0);

  /// Solves A x = b with the last successful factorization. \pre factorize() returned true.
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs) const;
  /// Solves for several right-hand sides at once (columns of `rhs`).
  Eigen::MatrixXd solve(const Eigen::MatrixXd& rhs) const;

  /// The two halves of solve() for A = P^T L L^T P (P the fill-reducing permutation):
  /// y = L^{-1} P b, and x = P^T L^{-T} y, so that solve_upper(solve_lower(b)) = A^{-1} b.
  /// For preconditioners that couple several factorizations (B M B^T with B = P^T L).
  /// \pre factorize() returned true
  Eigen::VectorXd solve_lower(const Eigen::VectorXd& rhs) const;
  Eigen::VectorXd solve_upper(const Eigen::VectorXd& rhs) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace shellspline::solve
