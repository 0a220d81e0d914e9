#include "geodesic/warm_start.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/SparseCore>

#include "common/error.h"
#include "solve/sparse_cholesky.h"

namespace shellspline::geodesic {
namespace {

Eigen::Vector3d vertex(const Eigen::VectorXd& shell, std::uint32_t v) {
  return shell.segment<3>(3 * v);
}

/// The edge vectors (j - i, k - i) and unit normal of a face as the columns of a matrix.
Eigen::Matrix3d face_frame(const Eigen::VectorXd& shell, const std::uint32_t* face) {
  Eigen::Matrix3d frame;
  frame.col(0) = vertex(shell, face[1]) - vertex(shell, face[0]);
  frame.col(1) = vertex(shell, face[2]) - vertex(shell, face[0]);
  frame.col(2) = frame.col(0).cross(frame.col(1)).normalized();
  return frame;
}

}  // namespace

std::vector<Eigen::VectorXd> rotation_interpolated_path(
    const mesh::Topology& topology, const Eigen::VectorXd& a, const Eigen::VectorXd& b, int steps,
    const std::vector<std::uint32_t>& fixed_vertices) {
  const std::size_t vertex_count = topology.vertex_count;
  const std::size_t face_count = topology.face_count();
  // Step 1: the polar factors of every face's deformation gradient from a to b.
  std::vector<Eigen::Quaterniond> rotations(face_count);
  std::vector<Eigen::Matrix3d> stretches(face_count);
  for (std::size_t f = 0; f < face_count; ++f) {
    const std::uint32_t* face = &topology.faces[3 * f];
    const Eigen::Matrix3d gradient = face_frame(b, face) * face_frame(a, face).inverse();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(gradient,
                                                Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d u = svd.matrixU();
    Eigen::Vector3d sigma = svd.singularValues();
    if ((u * svd.matrixV().transpose()).determinant() < 0.0) {
      u.col(2) = -u.col(2);
      sigma[2] = -sigma[2];
    }
    const Eigen::Matrix3d rotation = u * svd.matrixV().transpose();
    rotations[f] = Eigen::Quaterniond(rotation);
    stretches[f] = svd.matrixV() * sigma.asDiagonal() * svd.matrixV().transpose();
  }

  // Step 2: the least-squares system over the faces' edges (a graph Laplacian), with the fixed
  // vertices (or, without them, vertex 0 and then the centroid) held.
  std::vector<char> held(vertex_count, 0);
  for (const std::uint32_t v : fixed_vertices) held[v] = 1;
  if (fixed_vertices.empty()) held[0] = 1;
  std::vector<int> unknown(vertex_count, -1);
  int unknown_count = 0;
  for (std::size_t v = 0; v < vertex_count; ++v)
    if (!held[v]) unknown[v] = unknown_count++;
  std::vector<Eigen::Triplet<double>> entries;
  for (std::size_t f = 0; f < face_count; ++f)
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t i = topology.faces[3 * f + c], j = topology.faces[3 * f + (c + 1) % 3];
      if (unknown[i] >= 0) entries.emplace_back(unknown[i], unknown[i], 1.0);
      if (unknown[j] >= 0) entries.emplace_back(unknown[j], unknown[j], 1.0);
      if (unknown[i] >= 0 && unknown[j] >= 0) {
        entries.emplace_back(std::max(unknown[i], unknown[j]), std::min(unknown[i], unknown[j]),
                             -1.0);
      }
    }
  Eigen::SparseMatrix<double> laplacian(unknown_count, unknown_count);
  laplacian.setFromTriplets(entries.begin(), entries.end());
  solve::SparseCholesky cholesky;
  if (unknown_count > 0 && !cholesky.factorize(laplacian))
    throw Error(ExitCode::other, "initial guess", "the mesh's edge graph is not connected");

  // Step 3: one solve per frame: the edges follow the interpolated gradients.
  std::vector<Eigen::VectorXd> path;
  for (int k = 1; k < steps; ++k) {
    const double t = static_cast<double>(k) / steps;
    const Eigen::VectorXd line = (1.0 - t) * a + t * b;
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(unknown_count, 3);
    for (std::size_t f = 0; f < face_count; ++f) {
      const Eigen::Matrix3d gradient =
          Eigen::Quaterniond::Identity().slerp(t, rotations[f]).toRotationMatrix() *
          ((1.0 - t) * Eigen::Matrix3d::Identity() + t * stretches[f]);
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t i = topology.faces[3 * f + c], j = topology.faces[3 * f + (c + 1) % 3];
        const Eigen::Vector3d target = gradient * (vertex(a, j) - vertex(a, i));
        // (x_j - x_i - target)^2: held vertices move to the right-hand side.
        if (unknown[j] >= 0) {
          rhs.row(unknown[j]) += target.transpose();
          if (unknown[i] < 0) rhs.row(unknown[j]) += vertex(line, i).transpose();
        }
        if (unknown[i] >= 0) {
          rhs.row(unknown[i]) -= target.transpose();
          if (unknown[j] < 0) rhs.row(unknown[i]) += vertex(line, j).transpose();
        }
      }
    }
    const Eigen::MatrixXd solution = unknown_count > 0 ? cholesky.solve(rhs) : rhs;
    Eigen::VectorXd shell = line;
    for (std::size_t v = 0; v < vertex_count; ++v)
      if (unknown[v] >= 0)
        shell.segment<3>(3 * static_cast<Eigen::Index>(v)) = solution.row(unknown[v]).transpose();
    if (fixed_vertices.empty()) {
      // Only the shape is determined: put the centroid on the line.
      Eigen::Vector3d shift = Eigen::Vector3d::Zero();
      for (std::size_t v = 0; v < vertex_count; ++v)
        shift += (line - shell).segment<3>(3 * static_cast<Eigen::Index>(v));
      shift /= static_cast<double>(vertex_count);
      for (std::size_t v = 0; v < vertex_count; ++v)
        shell.segment<3>(3 * static_cast<Eigen::Index>(v)) += shift;
    }
    path.push_back(std::move(shell));
  }
  return path;
}

}  // namespace shellspline::geodesic
