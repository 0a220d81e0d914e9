#pragma once
/// \file
/// The fixed linear systems of prolongation by detail transfer: the cotangent Laplacian of the
/// fine mesh with weights averaged over reference shells, and quadratic energies on it that
/// hold some vertices at given positions (the thin-plate base surface through the coarse
/// vertices, and the Poisson reconstruction from target edge vectors). Their matrices depend
/// only on the connectivity and the fixed weights: each is factorized once, and every solve
/// (any frame, any thread) reuses the factorization.

#include <cstdint>
#include <vector>

#include <Eigen/Sparse>

#include "mesh/topology.h"

namespace shellspline::multires {

/// Cotangent weights and vertex areas averaged over reference shells.
struct CotangentLaplacian {
  /// #F*3: half the cotangent of each corner's angle, the weight of the opposite side
  /// (corner c of face f weighs side (c+1, c+2)).
  std::vector<double> corner_weights;
  std::vector<double> vertex_areas;       ///< #V lumped (barycentric) areas
  Eigen::SparseMatrix<double> stiffness;  ///< #V x #V: sum over sides of w (e_a - e_b)(e_a - e_b)^T
};

/// \param reference_poses shells (#V*3 each) without degenerate triangles
CotangentLaplacian cotangent_laplacian(const mesh::Topology& topology,
                                       const std::vector<std::vector<double>>& reference_poses);

/// Minimiser of 1/2 x^T A x - b^T x over the positions of the free vertices (each coordinate
/// separately), the constrained vertices held at given positions.
class ConstrainedSystem {
 public:
  /// \param matrix      #V x #V symmetric, positive definite once the constrained vertices are
  ///                    held (every connected component of `topology` has one)
  /// \param constrained increasing vertex indices
  /// \throw Error (exit 3) when a connected component has no constrained vertex or the system
  ///        is not positive definite.
  ConstrainedSystem(const mesh::Topology& topology, const Eigen::SparseMatrix<double>& matrix,
                    std::vector<std::uint32_t> constrained);

  const std::vector<std::uint32_t>& constrained() const { return constrained_; }

  /// \param values #C*3 positions of the constrained vertices, in the order of constrained()
  /// \param load   #V*3 vector b, or empty for b = 0
  /// \param x      #V*3 result; constrained vertices get their values
  /// Thread-safe and deterministic: the same arguments give the same bits.
  void solve(const std::vector<double>& values, const std::vector<double>& load,
             std::vector<double>& x) const;

 private:
  std::size_t vertex_count_;
  std::vector<std::uint32_t> constrained_;
  std::vector<std::uint32_t> free_;       ///< the other vertices, increasing
  Eigen::SparseMatrix<double> coupling_;  ///< A_FC: #free x #C
  // LDL^T of P A_FF P^T: unit lower L (strictly lower part, compressed columns) and D.
  std::vector<std::int32_t> permutation_;  ///< row i of P A_FF P^T is row permutation_[i] of A_FF
  std::vector<std::int32_t> column_starts_, row_indices_;
  std::vector<double> lower_values_, diagonal_;
};

}  // namespace shellspline::multires
