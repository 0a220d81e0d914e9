#include "solve/sparse_cholesky.h"

#include <Eigen/CholmodSupport>

namespace shellspline::solve {

namespace {

/// Eigen's CHOLMOD wrapper with access to the factor, for the half solves.
class SupernodalFactor
    : public Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> {
 public:
  /// x = op(b) for CHOLMOD's `system` (CHOLMOD_P, CHOLMOD_L, CHOLMOD_Lt, CHOLMOD_Pt, ...).
  Eigen::VectorXd apply(int system, const Eigen::VectorXd& b) const {
    cholmod_dense view{};
    view.nrow = view.nzmax = view.d = static_cast<std::size_t>(b.size());
    view.ncol = 1;
    view.x = const_cast<double*>(b.data());
    view.xtype = CHOLMOD_REAL;
    view.dtype = CHOLMOD_DOUBLE;
    cholmod_common& common = const_cast<SupernodalFactor*>(this)->cholmod();
    cholmod_dense* x = cholmod_solve(system, m_cholmodFactor, &view, &common);
    Eigen::VectorXd out =
        Eigen::Map<const Eigen::VectorXd>(static_cast<const double*>(x->x), b.size());
    cholmod_free_dense(&x, &common);
    return out;
  }
};

}  // namespace

struct SparseCholesky::Impl {
  SupernodalFactor factor;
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

Eigen::VectorXd SparseCholesky::solve_lower(const Eigen::VectorXd& rhs) const {
  return impl_->factor.apply(CHOLMOD_L, impl_->factor.apply(CHOLMOD_P, rhs));
}

Eigen::VectorXd SparseCholesky::solve_upper(const Eigen::VectorXd& rhs) const {
  return impl_->factor.apply(CHOLMOD_Pt, impl_->factor.apply(CHOLMOD_Lt, rhs));
}

}  // namespace shellspline::solve
