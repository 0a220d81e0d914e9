#include "shells/deformation_energy.h"

#include <algorithm>

namespace shellspline::shells {

void reset_to_pattern(Eigen::SparseMatrix<double>& matrix,
                      const Eigen::SparseMatrix<double>& pattern) {
  if (matrix.rows() != pattern.rows() || matrix.cols() != pattern.cols() ||
      matrix.nonZeros() != pattern.nonZeros() || !matrix.isCompressed()) {
    matrix = pattern;
    return;
  }
  std::fill(matrix.valuePtr(), matrix.valuePtr() + matrix.nonZeros(), 0.0);
}

Eigen::SparseMatrix<double> symmetric_from_lower(const Eigen::SparseMatrix<double>& lower) {
  Eigen::SparseMatrix<double> full = lower.selfadjointView<Eigen::Lower>();
  return full;
}

EuclideanEnergy::EuclideanEnergy(std::size_t dimension) : dimension_(dimension) {
  const auto n = static_cast<Eigen::Index>(dimension);
  pattern_.resize(n, n);
  pattern_.resizeNonZeros(n);
  for (Eigen::Index i = 0; i <= n; ++i) pattern_.outerIndexPtr()[i] = static_cast<int>(i);
  for (Eigen::Index i = 0; i < n; ++i) {
    pattern_.innerIndexPtr()[i] = static_cast<int>(i);
    pattern_.valuePtr()[i] = 0.0;
  }
}

double EuclideanEnergy::value(const Eigen::VectorXd& s, const Eigen::VectorXd& t) const {
  return (s - t).squaredNorm();
}

void EuclideanEnergy::evaluate(const Eigen::VectorXd& s, const Eigen::VectorXd& t, unsigned parts,
                               EnergyEvaluation& out) const {
  if (parts & part_value) out.value = value(s, t);
  if (parts & part_gradient_1) out.gradient_1 = 2.0 * (s - t);
  if (parts & part_gradient_2) out.gradient_2 = -2.0 * (s - t);
  const auto fill = [&](Eigen::SparseMatrix<double>& matrix, double diagonal) {
    reset_to_pattern(matrix, pattern_);
    std::fill(matrix.valuePtr(), matrix.valuePtr() + matrix.nonZeros(), diagonal);
  };
  if (parts & part_hessian_11) fill(out.hessian_11, 2.0);
  if (parts & part_hessian_22) fill(out.hessian_22, 2.0);
  if (parts & part_hessian_12) fill(out.hessian_12, -2.0);
}

}  // namespace shellspline::shells
