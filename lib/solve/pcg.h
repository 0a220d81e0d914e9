#pragma once
/// \file
/// Preconditioned conjugate gradients for symmetric positive (semi)definite systems given as
/// operators, so that matrix-free products and factorizations of nearby matrices can serve
/// as the matrix and the preconditioner. Serial and deterministic.

#include <Eigen/Core>

#include <functional>

namespace shellspline::solve {

/// y = Op(v), y already sized like v.
using LinearOperator = std::function<void(const Eigen::VectorXd& v, Eigen::VectorXd& y)>;

/// How preconditioned_cg() measures the residual r = b - A x for its stopping test.
enum class PcgStop {
  residual,  ///< |r| <= tol |b|
  /// sqrt(r^T M r) <= tol sqrt(b^T M b): with M ~ A^{-1} close to the energy norm of the
  /// error, which weighs errors along soft directions by their small stiffness. A poor M can
  /// make this norm small too early, so |r| <= sqrt(tol) |b| must hold as well.
  preconditioned_residual,
};

/// Options of preconditioned_cg().
struct PcgOptions {
  double relative_tolerance = 1e-2;  ///< tol of the stopping test
  int max_iterations = 100;
  PcgStop stop = PcgStop::residual;
};

/// What preconditioned_cg() did.
struct PcgResult {
  int iterations = 0;              ///< matrix products (= preconditioner applications)
  double relative_residual = 1.0;  ///< the stopping test's relative residual at the end
  bool converged = false;
  bool breakdown = false;  ///< a direction of non-positive curvature was met
};

/// Solves A x = b from x = 0 with the preconditioner M ~ A^{-1}. On a breakdown (p^T A p <= 0,
/// e.g. an indefinite preconditioner) it keeps the iterate reached so far.
/// \param x resized and overwritten
PcgResult preconditioned_cg(const LinearOperator& matrix, const LinearOperator& preconditioner,
                            const Eigen::VectorXd& b, Eigen::VectorXd& x,
                            const PcgOptions& options);

}  // namespace shellspline::solve
