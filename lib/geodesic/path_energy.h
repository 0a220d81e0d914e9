#pragma once
/// \file
/// The discrete path energy E = scale * sum_{k=1..K} W[s_{k-1}, s_k] (paper eq. 3, scale = K)
/// with s_0 and s_K fixed, as a Newton problem over the free coordinates of s_1 .. s_{K-1}.
/// Its Hessian is block tridiagonal: diagonal blocks W_,22[s_{k-1}, s_k] + W_,11[s_k, s_{k+1}],
/// coupling blocks W_,21[s_k, s_{k+1}] = W_,12^T, gathered from the energy's fixed patterns into
/// one fixed pattern in a precomputed order.

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <vector>

#include "shells/deformation_energy.h"
#include "solve/newton.h"

namespace shellspline::geodesic {

class PathEnergyProblem final : public solve::NewtonProblem {
 public:
  /// \param start, end      the fixed shells s_0 and s_K
  /// \param interior        s_1 .. s_{K-1} (K - 1 >= 1 of them): the initial guess; coordinates
  ///                        not listed in `free` keep these values
  /// \param free            for each interior shell, its free coordinates (sorted)
  /// \param scale           the factor in front of the sum (K for eq. 3, 1 for a midpoint)
  PathEnergyProblem(const shells::DeformationEnergy& energy, Eigen::VectorXd start,
                    Eigen::VectorXd end, std::vector<Eigen::VectorXd> interior,
                    std::vector<std::vector<int>> free, double scale);

  /// The free coordinates of the current interior shells, concatenated.
  Eigen::VectorXd free_values() const;
  /// Sets the interior shells' free coordinates from `x` (as free_values orders them).
  void set_free_values(const Eigen::VectorXd& x);
  /// The interior shells s_1 .. s_{K-1}.
  const std::vector<Eigen::VectorXd>& interior() const { return interior_; }
  std::vector<Eigen::VectorXd>& interior() { return interior_; }
  /// W[s_{k-1}, s_k] for k = 1 .. K (without the scale).
  std::vector<double> step_energies() const;

  double value(const Eigen::VectorXd& x) override;
  double derivatives(const Eigen::VectorXd& x, Eigen::VectorXd& gradient,
                     Eigen::SparseMatrix<double>& hessian_lower) override;
  /// sqrt(sum over the interior shells of |scale W_,2[s_{k-1}, s_k]|^2 + |scale W_,1[s_k,
  /// s_{k+1}]|^2) at the last derivatives() call: the forces that balance at a geodesic.
  double gradient_scale() const override { return gradient_scale_; }
  /// One block per interior shell.
  std::vector<Eigen::Index> hessian_blocks() const override { return offset_; }

 private:
  /// Shell k of the path (0 = start, K = end) with the interior shells as they are.
  const Eigen::VectorXd& shell(std::size_t k) const;
  void build_pattern();

  const shells::DeformationEnergy& energy_;
  Eigen::VectorXd start_, end_;
  std::vector<Eigen::VectorXd> interior_;
  std::vector<std::vector<int>> free_;
  std::vector<Eigen::Index> offset_;  ///< start of each interior shell's unknowns
  double scale_;
  Eigen::SparseMatrix<double> pattern_;
  /// For interior shell k: (path entry, energy lower-pattern entry) of its diagonal block.
  std::vector<std::vector<std::pair<int, int>>> diagonal_map_;
  /// For k and k + 1: (path entry, energy full-pattern entry of W_,12[s_k, s_{k+1}]).
  std::vector<std::vector<std::pair<int, int>>> coupling_map_;
  shells::EnergyEvaluation evaluation_;
  double gradient_scale_ = 0.0;
};

}  // namespace shellspline::geodesic
