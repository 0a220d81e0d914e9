#include "solve/block_cg.h"

#include <cmath>

#include "common/parallel.h"

namespace shellspline::solve {

BlockJacobiCG::BlockJacobiCG(const Eigen::SparseMatrix<double>& pattern,
                             std::vector<Eigen::Index> offsets)
    : offsets_(std::move(offsets)) {
  const std::size_t block_count = offsets_.size() - 1;
  blocks_.resize(block_count);
  maps_.resize(block_count);
  factors_.resize(block_count);
  for (std::size_t b = 0; b < block_count; ++b) {
    const Eigen::Index begin = offsets_[b], size = offsets_[b + 1] - begin;
    std::vector<int> outer(static_cast<std::size_t>(size) + 1, 0), inner;
    for (Eigen::Index c = 0; c < size; ++c) {
      const Eigen::Index column = begin + c;
      for (int j = pattern.outerIndexPtr()[column]; j < pattern.outerIndexPtr()[column + 1]; ++j) {
        const int row = pattern.innerIndexPtr()[j];
        if (row >= begin + size) continue;
        maps_[b].emplace_back(static_cast<int>(inner.size()), j);
        inner.push_back(row - static_cast<int>(begin));
      }
      outer[static_cast<std::size_t>(c) + 1] = static_cast<int>(inner.size());
    }
    Eigen::SparseMatrix<double>& block = blocks_[b];
    block.resize(size, size);
    block.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
    std::copy(outer.begin(), outer.end(), block.outerIndexPtr());
    std::copy(inner.begin(), inner.end(), block.innerIndexPtr());
    std::fill(block.valuePtr(), block.valuePtr() + inner.size(), 0.0);
  }
}

bool BlockJacobiCG::factorize(const Eigen::SparseMatrix<double>& lower, double shift) {
  const std::size_t block_count = blocks_.size();
  for (std::size_t b = 0; b < block_count; ++b)
    for (const auto& [to, from] : maps_[b]) blocks_[b].valuePtr()[to] = lower.valuePtr()[from];
  bool ok = true;
  for (std::size_t b = 0; b < block_count && ok; ++b) ok = factors_[b].factorize(blocks_[b], shift);
  return ok;
}

Eigen::VectorXd BlockJacobiCG::precondition(const Eigen::VectorXd& r) const {
  Eigen::VectorXd z(r.size());
  for (std::size_t b = 0; b + 1 < offsets_.size(); ++b) {
    const Eigen::Index begin = offsets_[b], size = offsets_[b + 1] - begin;
    z.segment(begin, size) = factors_[b].solve(Eigen::VectorXd(r.segment(begin, size)));
  }
  return z;
}

bool BlockJacobiCG::solve(const Eigen::SparseMatrix<double>& lower, double shift,
                          const Eigen::VectorXd& rhs, double tolerance, int max_iterations,
                          Eigen::VectorXd& x, int& iterations) const {
  x.setZero(rhs.size());
  Eigen::VectorXd r = rhs;
  Eigen::VectorXd z = precondition(r);
  Eigen::VectorXd p = z;
  double rz = r.dot(z);
  const double target = tolerance * rhs.norm();
  for (iterations = 0; iterations < max_iterations; ++iterations) {
    if (r.norm() <= target) return true;
    const Eigen::VectorXd q = lower.selfadjointView<Eigen::Lower>() * p + shift * p;
    const double curvature = p.dot(q);
    if (!(curvature > 0.0)) return false;
    const double alpha = rz / curvature;
    x += alpha * p;
    r -= alpha * q;
    z = precondition(r);
    const double rz_next = r.dot(z);
    p = z + (rz_next / rz) * p;
    rz = rz_next;
  }
  return r.norm() <= target;
}

}  // namespace shellspline::solve
