#pragma once
/// \file
/// Sparse Cholesky factors (CHOLMOD, supernodal) meant to be shared between threads: one
/// symbolic analysis per sparsity pattern, any number of numeric factors made from it, and
/// solves that several threads may run at once on one factor, each with its own workspace.
/// (SparseCholesky in sparse_cholesky.h is the simpler single-thread wrapper.)

#include <Eigen/Sparse>

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <vector>

struct cholmod_factor_struct;  // CHOLMOD's cholmod_factor

namespace shellspline::solve {

/// Per-thread CHOLMOD state: the cholmod_common object and the solve workspaces.
class CholmodWorkspace {
 public:
  CholmodWorkspace();
  ~CholmodWorkspace();
  CholmodWorkspace(const CholmodWorkspace&) = delete;
  CholmodWorkspace& operator=(const CholmodWorkspace&) = delete;

 private:
  friend class CholeskyAnalysis;
  friend class CholeskyFactor;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The symbolic analysis of a symmetric pattern (lower triangle, compressed column storage).
class CholeskyAnalysis {
 public:
  /// Analyses `lower`'s pattern. With block_size b > 1 the unknowns come in groups of b (the
  /// coordinates of a vertex) that share their pattern: the fill-reducing ordering is computed
  /// on the b-times smaller graph of the groups and expanded, which is much faster for meshes.
  CholeskyAnalysis(const Eigen::SparseMatrix<double>& lower, int block_size,
                   CholmodWorkspace& workspace);
  ~CholeskyAnalysis();
  CholeskyAnalysis(const CholeskyAnalysis&) = delete;
  CholeskyAnalysis& operator=(const CholeskyAnalysis&) = delete;

  /// Nonzeros of the factor L.
  double factor_nonzeros() const;
  /// Floating-point operations of one numeric factorization.
  double factorization_flops() const;

 private:
  friend class CholeskyFactor;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A numeric factor L L^T = A + shift I for a matrix with the analysed pattern.
class CholeskyFactor {
 public:
  explicit CholeskyFactor(const CholeskyAnalysis& analysis, CholmodWorkspace& workspace);
  ~CholeskyFactor();
  CholeskyFactor(const CholeskyFactor&) = delete;
  CholeskyFactor& operator=(const CholeskyFactor&) = delete;

  /// Factorizes `lower` + shift I (`lower` must have the analysed pattern).
  /// \return false when the matrix is not numerically positive definite.
  bool factorize(const Eigen::SparseMatrix<double>& lower, double shift,
                 CholmodWorkspace& workspace);

  /// Solves (A + shift I) x = b. Safe to call from several threads at once, each with its
  /// own workspace. \pre factorize() returned true
  void solve(const Eigen::VectorXd& rhs, Eigen::VectorXd& solution,
             CholmodWorkspace& workspace) const;

  /// Bytes held by the numeric factor.
  std::size_t bytes() const;

 private:
  friend class SinglePrecisionFactor;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A copy of a factor in single precision, for preconditioning: half the memory and half the
/// memory traffic of a solve, which is what limits it. The solve itself runs in double.
/// Solves may run in several threads at once.
class SinglePrecisionFactor {
 public:
  /// Factors with fewer entries are not split for two cores: a helper thread would cost more
  /// than it saves.
  static constexpr std::size_t default_split_minimum = std::size_t{1} << 24;

  /// A rounded copy. \pre factor holds a successful factorization
  explicit SinglePrecisionFactor(const CholeskyFactor& factor,
                                 std::size_t split_minimum = default_split_minimum);
  /// Rounds `factor` in its own memory and frees it: the floats are packed into the front of
  /// its double values, whose back half goes back to the system, so that no second block is
  /// allocated and faulted in (the elephant's factor: 1.1 GB of doubles, 0.56 GB of floats).
  /// \pre as above
  explicit SinglePrecisionFactor(std::unique_ptr<CholeskyFactor> factor,
                                 std::size_t split_minimum = default_split_minimum);

  /// Solves L L^T x = b with the rounded factor, the two halves of a large factor's tree on two
  /// cores when another is idle (common/idle_cores.h); the result is the same either way.
  /// \param scratch reused between calls
  void solve(const Eigen::VectorXd& rhs, Eigen::VectorXd& solution,
             std::vector<double>& scratch) const;

  std::size_t bytes() const;
  /// Whether the solves split the tree in two (a large factor whose tree splits well).
  bool is_split() const { return !halves_[0].empty(); }

 private:
  void copy_structure(const cholmod_factor_struct& l, std::size_t split_minimum);
  /// \param x the factor's double values (may be values_' own memory)
  void round_values(const cholmod_factor_struct& l, const double* x);
  /// Splits the supernodes into halves_ and top_: two subtrees of the elimination tree with about
  /// equal entries, which the solves can run at once, and the top above them; or all in the top
  /// where the factor has fewer than split_minimum entries or the halves would save little.
  void plan_split(std::size_t split_minimum);
  /// In `supernodes`' order: y := L^-1 y, restricted to their columns. \param u scratch
  void forward_substitute(const std::vector<int>& supernodes, double* y, double* u) const;
  /// In reverse order: y := L^-T y, restricted likewise. \param t scratch
  void back_substitute(const std::vector<int>& supernodes, double* y, double* t) const;

  std::size_t size_ = 0;
  std::vector<int> permutation_;          ///< row k of L is unknown permutation_[k]
  std::vector<int> first_column_;         ///< #supernodes + 1
  std::vector<int> row_start_;            ///< #supernodes + 1: into rows_
  std::vector<std::size_t> value_start_;  ///< #supernodes: into values_
  std::vector<int> rows_;
  struct FreeValues {
    void operator()(float* values) const noexcept { std::free(values); }
  };
  /// Each supernode's columns, each from its diagonal entry down (a lower trapezoid).
  std::unique_ptr<float[], FreeValues> values_;
  std::size_t value_count_ = 0;
  std::vector<double> inverse_diagonal_;  ///< #columns: 1 / the rounded diagonal entry
  /// Supernodes in ascending order: the two halves of the tree, and the top above them (all
  /// of them when the factor is not split).
  std::vector<int> halves_[2];
  std::vector<int> top_;
};

}  // namespace shellspline::solve
