#include "solve/sparse_cholesky.h"

#include <Eigen/CholmodSupport>

namespace shellspline::solve {

struct SparseCholesky::Impl {
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> factor;
  bool analyzed = false;
};

SparseCholesky::SparseCholesky() : impl_(std::make_unique<Impl>()) {
  // Indefinite matrices are an expected outcome (factorize() returns false): no warnings.
  impl_->factor.cholmod().print = 0;
}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

void SparseCholesky::analyze(const Eigen::SparseMatrix<double>& matrix) {
  impl_->factor.analyzePattern(matrix);
  impl_->analyzed = true;
}

bool SparseCholesky::analyzed() const {
  return impl_->analyzed;
}

bool SparseCholesky::factorize(const Eigen::SparseMatrix<double>& matrix, double shift) {
  if (!impl_->analyzed) analyze(matrix);
  impl_->factor.setShift(shift);
  impl_->factor.factorize(matrix);
  return impl_->factor.info() == Eigen::Success;
}

Eigen::VectorXd SparseCholesky::solve(const Eigen::VectorXd& rhs) const {
  return impl_->factor.solve(rhs);
}

Eigen::MatrixXd SparseCholesky::solve(const Eigen::MatrixXd& rhs) const {
  return impl_->factor.solve(rhs);
}

}  // namespace shellspline::solve
