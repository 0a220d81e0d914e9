#pragma once
/// \file
/// Conjugate gradients for a sparse symmetric matrix (lower triangle stored) plus a shift,
/// preconditioned by the Cholesky factors of its diagonal blocks (block Jacobi). For the
/// block-tridiagonal Hessians of long paths, whose full factorization fills like a 3-D problem,
/// while each block is a surface problem that factors cheaply.

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <vector>

#include "solve/sparse_cholesky.h"

namespace shellspline::solve {

class BlockJacobiCG {
 public:
  /// \param pattern  lower triangle with the pattern of every later matrix
  /// \param offsets  block starts, ascending from 0 to pattern.rows()
  BlockJacobiCG(const Eigen::SparseMatrix<double>& pattern, std::vector<Eigen::Index> offsets);

  /// Factorizes every diagonal block of `lower` + shift I (symbolic analysis on the first call).
  /// \return false when a block is not positive definite.
  bool factorize(const Eigen::SparseMatrix<double>& lower, double shift);

  /// Solves (lower + shift I) x = rhs to |residual| <= tolerance |rhs|, from x = 0.
  /// \return false on negative curvature (the matrix is not positive definite) or when the
  ///         iteration limit is reached first; x is then the last iterate.
  /// \pre factorize() succeeded with the same matrix and shift.
  bool solve(const Eigen::SparseMatrix<double>& lower, double shift, const Eigen::VectorXd& rhs,
             double tolerance, int max_iterations, Eigen::VectorXd& x, int& iterations) const;

 private:
  Eigen::VectorXd precondition(const Eigen::VectorXd& r) const;

  std::vector<Eigen::Index> offsets_;
  std::vector<Eigen::SparseMatrix<double>> blocks_;
  std::vector<std::vector<std::pair<int, int>>> maps_;  ///< (block entry, matrix entry)
  std::vector<SparseCholesky> factors_;
};

}  // namespace shellspline::solve
