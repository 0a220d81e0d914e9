#include "solve/pcg.h"

#include <algorithm>
#include <cmath>

namespace shellspline::solve {

PcgResult preconditioned_cg(const LinearOperator& matrix, const LinearOperator& preconditioner,
                            const Eigen::VectorXd& b, Eigen::VectorXd& x,
                            const PcgOptions& options) {
  PcgResult result;
  x.setZero(b.size());
  if (b.squaredNorm() == 0.0) {
    result.relative_residual = 0.0;
    result.converged = true;
    return result;
  }
  // Step 1: r = b, z = M r, p = z.
  Eigen::VectorXd r = b, z(b.size()), p(b.size()), q(b.size());
  preconditioner(r, z);
  p = z;
  double rz = r.dot(z);
  const bool euclidean = options.stop == PcgStop::residual;
  const double b_euclidean_norm = b.norm();
  const double b_norm = euclidean ? b_euclidean_norm : std::sqrt(std::max(rz, 0.0));
  // Step 2: the usual recurrences until the stopping test holds.
  while (result.iterations < options.max_iterations) {
    matrix(p, q);
    ++result.iterations;
    const double curvature = p.dot(q);
    if (!(curvature > 0.0) || !(rz > 0.0)) {
      result.breakdown = true;
      break;
    }
    const double alpha = rz / curvature;
    x.noalias() += alpha * p;
    r.noalias() -= alpha * q;
    if (euclidean) {
      result.relative_residual = r.norm() / b_norm;
      if (result.relative_residual <= options.relative_tolerance) {
        result.converged = true;
        break;
      }
    }
    // The preconditioned residual comes with the next direction's z at no extra cost.
    preconditioner(r, z);
    const double rz_next = r.dot(z);
    if (!euclidean) {
      result.relative_residual = std::sqrt(std::max(rz_next, 0.0)) / b_norm;
      if (result.relative_residual <= options.relative_tolerance &&
          r.norm() <= std::sqrt(options.relative_tolerance) * b_euclidean_norm) {
        result.converged = true;
        break;
      }
    }
    p = z + (rz_next / rz) * p;
    rz = rz_next;
  }
  return result;
}

}  // namespace shellspline::solve
