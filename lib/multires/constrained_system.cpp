#include "multires/constrained_system.h"

#include <Eigen/SparseCholesky>

#include <cmath>

#include "cl/element_shim.h"
#include "common/error.h"

namespace shellspline::multires {
namespace {

using element::double3;

/// Throws when a connected component of the mesh has no constrained vertex.
void check_components(const mesh::Topology& topology, const std::vector<char>& is_constrained) {
  std::vector<std::uint32_t> component(topology.vertex_count);
  for (std::uint32_t v = 0; v < topology.vertex_count; ++v) component[v] = v;
  const auto root = [&](std::uint32_t v) {
    while (component[v] != v) v = component[v] = component[component[v]];
    return v;
  };
  for (std::size_t e = 0; e < topology.edge_count(); ++e) {
    const std::uint32_t a = root(topology.edge_vertices[2 * e]);
    const std::uint32_t b = root(topology.edge_vertices[2 * e + 1]);
    component[std::max(a, b)] = std::min(a, b);
  }
  std::vector<char> held(topology.vertex_count, 0);
  for (std::uint32_t v = 0; v < topology.vertex_count; ++v)
    if (is_constrained[v]) held[root(v)] = 1;
  for (std::uint32_t v = 0; v < topology.vertex_count; ++v)
    if (!held[root(v)])
      throw_bad_input("prolongation", "the connected component of fine vertex " +
                                          std::to_string(v) + " has no coarse vertex");
}

}  // namespace

CotangentLaplacian cotangent_laplacian(const mesh::Topology& topology,
                                       const std::vector<std::vector<double>>& reference_poses) {
  CotangentLaplacian laplacian;
  laplacian.corner_weights.assign(topology.faces.size(), 0.0);
  laplacian.vertex_areas.assign(topology.vertex_count, 0.0);
  const double scale = 1.0 / double(reference_poses.size());
  for (const std::vector<double>& x : reference_poses)
    for (std::size_t f = 0; f < topology.face_count(); ++f) {
      const std::uint32_t* v = &topology.faces[3 * f];
      const double3 p[3] = {element::vload3(v[0], x.data()), element::vload3(v[1], x.data()),
                            element::vload3(v[2], x.data())};
      const double twice_area = element::length(element::cross(p[1] - p[0], p[2] - p[0]));
      for (int c = 0; c < 3; ++c) {
        const int a = (c + 1) % 3, b = (c + 2) % 3;
        laplacian.corner_weights[3 * f + c] +=
            0.5 * scale * element::dot(p[a] - p[c], p[b] - p[c]) / twice_area;
        laplacian.vertex_areas[v[c]] += scale * twice_area / 6.0;
      }
    }
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(4 * topology.faces.size());
  for (std::size_t f = 0; f < topology.face_count(); ++f)
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t a = topology.faces[3 * f + (c + 1) % 3];
      const std::uint32_t b = topology.faces[3 * f + (c + 2) % 3];
      const double w = laplacian.corner_weights[3 * f + c];
      entries.emplace_back(a, b, -w);
      entries.emplace_back(b, a, -w);
      entries.emplace_back(a, a, w);
      entries.emplace_back(b, b, w);
    }
  const auto n = Eigen::Index(topology.vertex_count);
  laplacian.stiffness.resize(n, n);
  laplacian.stiffness.setFromTriplets(entries.begin(), entries.end());
  return laplacian;
}

ConstrainedSystem::ConstrainedSystem(const mesh::Topology& topology,
                                     const Eigen::SparseMatrix<double>& matrix,
                                     std::vector<std::uint32_t> constrained)
    : vertex_count_(topology.vertex_count), constrained_(std::move(constrained)) {
  const std::size_t n = vertex_count_;
  // Step 1: the free vertices and every vertex's index within its group.
  std::vector<char> is_constrained(n, 0);
  for (const std::uint32_t v : constrained_) is_constrained[v] = 1;
  check_components(topology, is_constrained);
  std::vector<std::int32_t> group_index(n);
  for (std::uint32_t v = 0, c = 0, f = 0; v < n; ++v) {
    if (is_constrained[v]) {
      group_index[v] = std::int32_t(c++);
    } else {
      group_index[v] = std::int32_t(f++);
      free_.push_back(v);
    }
  }

  // Step 2: split into the free block A_FF and the coupling A_FC.
  std::vector<Eigen::Triplet<double>> free_entries, coupling_entries;
  for (Eigen::Index column = 0; column < matrix.outerSize(); ++column)
    for (Eigen::SparseMatrix<double>::InnerIterator it(matrix, column); it; ++it) {
      const auto row = std::size_t(it.row()), col = std::size_t(it.col());
      if (is_constrained[row]) continue;
      (is_constrained[col] ? coupling_entries : free_entries)
          .emplace_back(group_index[row], group_index[col], it.value());
    }
  const auto free_count = Eigen::Index(free_.size());
  Eigen::SparseMatrix<double> free_block(free_count, free_count);
  free_block.setFromTriplets(free_entries.begin(), free_entries.end());
  coupling_.resize(free_count, Eigen::Index(constrained_.size()));
  coupling_.setFromTriplets(coupling_entries.begin(), coupling_entries.end());
  if (free_count == 0) return;

  // Step 3: factorize once (simplicial LDL^T, AMD ordering: no BLAS, so the factor and every
  // solve are deterministic) and keep the factor as flat arrays for thread-safe solves.
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> factor(free_block);
  const Eigen::VectorXd diagonal = factor.vectorD();
  if (factor.info() != Eigen::Success || !(diagonal.minCoeff() > 0))
    throw_bad_input("prolongation", "a detail-transfer system is not positive definite");
  const auto& indices = factor.permutationP().indices();
  permutation_.assign(std::size_t(free_count), 0);
  for (Eigen::Index i = 0; i < free_count; ++i)
    permutation_[std::size_t(indices[i])] = std::int32_t(i);
  const Eigen::SparseMatrix<double>& lower = factor.matrixL().nestedExpression();
  column_starts_.assign(lower.outerIndexPtr(), lower.outerIndexPtr() + free_count + 1);
  row_indices_.assign(lower.innerIndexPtr(), lower.innerIndexPtr() + lower.nonZeros());
  lower_values_.assign(lower.valuePtr(), lower.valuePtr() + lower.nonZeros());
  diagonal_.assign(diagonal.data(), diagonal.data() + free_count);
}

void ConstrainedSystem::solve(const std::vector<double>& values, const std::vector<double>& load,
                              std::vector<double>& x) const {
  x.resize(3 * vertex_count_);
  for (std::size_t c = 0; c < constrained_.size(); ++c)
    for (int a = 0; a < 3; ++a) x[3 * constrained_[c] + a] = values[3 * c + a];
  const std::size_t free_count = free_.size();
  if (free_count == 0) return;

  // Step 1: right-hand side b_F - A_FC c, permuted: y[i] is row permutation_[i] of it.
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> held(
      values.data(), Eigen::Index(constrained_.size()), 3);
  const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> coupled = coupling_ * held;
  std::vector<double> y(3 * free_count);
  for (std::size_t i = 0; i < free_count; ++i) {
    const auto row = std::size_t(permutation_[i]);
    for (int a = 0; a < 3; ++a)
      y[3 * i + a] =
          (load.empty() ? 0.0 : load[3 * free_[row] + a]) - coupled(Eigen::Index(row), a);
  }

  // Step 2: L z = y (columns forward), D w = z, L^T u = w (backward), all three coordinates
  // in one sweep over the factor.
  for (std::size_t j = 0; j < free_count; ++j) {
    const double y0 = y[3 * j], y1 = y[3 * j + 1], y2 = y[3 * j + 2];
    for (std::int32_t p = column_starts_[j]; p < column_starts_[j + 1]; ++p) {
      double* target = &y[3 * std::size_t(row_indices_[std::size_t(p)])];
      const double l = lower_values_[std::size_t(p)];
      target[0] -= l * y0;
      target[1] -= l * y1;
      target[2] -= l * y2;
    }
  }
  for (std::size_t j = 0; j < free_count; ++j)
    for (int a = 0; a < 3; ++a) y[3 * j + a] /= diagonal_[j];
  for (std::size_t j = free_count; j-- > 0;) {
    double sum0 = 0, sum1 = 0, sum2 = 0;
    for (std::int32_t p = column_starts_[j]; p < column_starts_[j + 1]; ++p) {
      const double* source = &y[3 * std::size_t(row_indices_[std::size_t(p)])];
      const double l = lower_values_[std::size_t(p)];
      sum0 += l * source[0];
      sum1 += l * source[1];
      sum2 += l * source[2];
    }
    y[3 * j] -= sum0;
    y[3 * j + 1] -= sum1;
    y[3 * j + 2] -= sum2;
  }

  // Step 3: undo the permutation into the free vertices.
  for (std::size_t i = 0; i < free_count; ++i)
    for (int a = 0; a < 3; ++a) x[3 * free_[std::size_t(permutation_[i])] + a] = y[3 * i + a];
}

}  // namespace shellspline::multires
