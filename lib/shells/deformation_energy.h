#pragma once
/// \file
/// The abstract deformation energy W[s, t] that the geodesic and spline solvers work through:
/// its value, both gradients and its Hessian blocks as sparse matrices with a fixed pattern.
/// Instances: the discrete-shells energy (shells/shell_energy.h) and the Euclidean energy
/// W = |s - t|^2, against which the solvers are tested with exact answers.

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <cstddef>
#include <vector>

namespace shellspline::shells {

/// Which parts of W an evaluation computes (bit flags; the same values as SS_WANT_* in
/// kernels/element_shell_energy.h).
enum EnergyPart : unsigned {
  part_value = 1u,
  part_gradient_1 = 2u,   ///< W_,1 = dW/ds
  part_gradient_2 = 4u,   ///< W_,2 = dW/dt
  part_hessian_11 = 8u,   ///< W_,11
  part_hessian_22 = 16u,  ///< W_,22
  part_hessian_12 = 32u,  ///< W_,12 (rows: s, columns: t); W_,21 is its transpose
  part_gradients = part_gradient_1 | part_gradient_2,
  part_hessians = part_hessian_11 | part_hessian_22 | part_hessian_12,
  part_all = part_value | part_gradients | part_hessians,
};

/// The result of DeformationEnergy::evaluate. Matrices keep the energy's fixed patterns, so an
/// evaluation reused across calls allocates nothing after the first.
struct EnergyEvaluation {
  double value = 0.0;
  Eigen::VectorXd gradient_1;              ///< n, W_,1[s, t]
  Eigen::VectorXd gradient_2;              ///< n, W_,2[s, t]
  Eigen::SparseMatrix<double> hessian_11;  ///< n x n, lower triangle of W_,11 (lower_pattern)
  Eigen::SparseMatrix<double> hessian_22;  ///< n x n, lower triangle of W_,22 (lower_pattern)
  Eigen::SparseMatrix<double> hessian_12;  ///< n x n, W_,12 (full_pattern); W_,21 = transpose
  std::vector<double> scratch;             ///< per-element values (internal)
};

/// W[s, t] on R^n (n = 3 #V for shells), with derivatives.
class DeformationEnergy {
 public:
  virtual ~DeformationEnergy() = default;

  /// n, the length of s and t.
  virtual std::size_t dimension() const = 0;
  /// True when W[R s + a, Q t + b] = W[s, t] for rotations R, Q and shifts a, b (the solvers
  /// then fix the rigid motion of every free shell).
  virtual bool rigid_motion_invariant() const = 0;
  /// The fixed pattern of the lower triangles of W_,11 and W_,22 (values 0).
  virtual const Eigen::SparseMatrix<double>& lower_pattern() const = 0;
  /// The fixed pattern of W_,12 (values 0); symmetric as a pattern and containing the lower one.
  virtual const Eigen::SparseMatrix<double>& full_pattern() const = 0;

  /// W[s, t]. \pre s, t have dimension() entries. Thread-safe.
  virtual double value(const Eigen::VectorXd& s, const Eigen::VectorXd& t) const = 0;
  /// The parts of W[s, t] selected by `parts` (EnergyPart flags) into `out`; the other fields
  /// of `out` are left as they are. Thread-safe for distinct `out`.
  virtual void evaluate(const Eigen::VectorXd& s, const Eigen::VectorXd& t, unsigned parts,
                        EnergyEvaluation& out) const = 0;
};

/// W[s, t] = |s - t|^2: geodesics are straight lines and midpoints averages.
class EuclideanEnergy final : public DeformationEnergy {
 public:
  explicit EuclideanEnergy(std::size_t dimension);

  std::size_t dimension() const override { return dimension_; }
  bool rigid_motion_invariant() const override { return false; }
  const Eigen::SparseMatrix<double>& lower_pattern() const override { return pattern_; }
  const Eigen::SparseMatrix<double>& full_pattern() const override { return pattern_; }
  double value(const Eigen::VectorXd& s, const Eigen::VectorXd& t) const override;
  void evaluate(const Eigen::VectorXd& s, const Eigen::VectorXd& t, unsigned parts,
                EnergyEvaluation& out) const override;

 private:
  std::size_t dimension_;
  Eigen::SparseMatrix<double> pattern_;  ///< the diagonal
};

/// Sets `matrix` to `pattern` with zero values, unless it already has the pattern's size and
/// number of entries (then only its values are zeroed).
void reset_to_pattern(Eigen::SparseMatrix<double>& matrix,
                      const Eigen::SparseMatrix<double>& pattern);

/// The symmetric matrix whose lower triangle is `lower` (for tests and dense checks).
Eigen::SparseMatrix<double> symmetric_from_lower(const Eigen::SparseMatrix<double>& lower);

}  // namespace shellspline::shells
