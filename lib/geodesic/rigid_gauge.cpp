#include "geodesic/rigid_gauge.h"

#include <Eigen/Dense>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace shellspline::geodesic {
namespace {

Eigen::Vector3d vertex(const Eigen::VectorXd& shell, Eigen::Index v) {
  return shell.segment<3>(3 * v);
}

Eigen::Index farthest_from(const Eigen::VectorXd& shell, const Eigen::Vector3d& point) {
  Eigen::Index best = 0;
  double best_distance = -1.0;
  for (Eigen::Index v = 0; v < shell.size() / 3; ++v) {
    const double distance = (vertex(shell, v) - point).squaredNorm();
    if (distance > best_distance) {
      best_distance = distance;
      best = v;
    }
  }
  return best;
}

Eigen::Index largest_axis(const Eigen::Vector3d& v) {
  Eigen::Index axis = 0;
  v.cwiseAbs().maxCoeff(&axis);
  return axis;
}

}  // namespace

std::vector<int> free_coordinates(const Eigen::VectorXd& shell,
                                  const std::vector<std::uint32_t>& fixed_vertices,
                                  bool pin_rigid_motion) {
  const Eigen::Index vertex_count = shell.size() / 3;
  std::vector<char> held(static_cast<std::size_t>(shell.size()), 0);
  if (!fixed_vertices.empty()) {
    if (pin_rigid_motion) {
      // Step 1: the fixed vertices must span a plane, or rotations about their line remain.
      const Eigen::Vector3d a = vertex(shell, fixed_vertices.front());
      double spread = 0.0, off_line = 0.0;
      Eigen::Vector3d direction = Eigen::Vector3d::Zero();
      for (const std::uint32_t v : fixed_vertices)
        if ((vertex(shell, v) - a).norm() > spread) {
          spread = (vertex(shell, v) - a).norm();
          direction = (vertex(shell, v) - a) / spread;
        }
      for (const std::uint32_t v : fixed_vertices)
        off_line = std::max(off_line, (vertex(shell, v) - a).cross(direction).norm());
      if (!(off_line > 1e-9 * spread))
        throw_bad_input("fixed vertices",
                        "they lie on a line and do not fix the rigid motions; "
                        "fix at least three vertices that span a plane, or none");
    }
    for (const std::uint32_t v : fixed_vertices)
      for (int axis = 0; axis < 3; ++axis) held[3 * v + axis] = 1;
  } else if (pin_rigid_motion && vertex_count >= 3) {
    // Step 2: vertex a far from the centroid, b far from a, c far from the line ab; hold all of
    // a, the two coordinates of b across the direction ab, and the coordinate of c that a
    // rotation about ab moves most.
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (Eigen::Index v = 0; v < vertex_count; ++v) centroid += vertex(shell, v);
    centroid /= static_cast<double>(vertex_count);
    const Eigen::Index a = farthest_from(shell, centroid);
    const Eigen::Index b = farthest_from(shell, vertex(shell, a));
    const Eigen::Vector3d ab = (vertex(shell, b) - vertex(shell, a)).normalized();
    Eigen::Index c = 0;
    double best = -1.0;
    for (Eigen::Index v = 0; v < vertex_count; ++v) {
      const double distance = (vertex(shell, v) - vertex(shell, a)).cross(ab).squaredNorm();
      if (distance > best) {
        best = distance;
        c = v;
      }
    }
    const Eigen::Index along = largest_axis(ab);
    const Eigen::Index swing = largest_axis(ab.cross(vertex(shell, c) - vertex(shell, a)));
    for (int axis = 0; axis < 3; ++axis) {
      held[static_cast<std::size_t>(3 * a + axis)] = 1;
      if (axis != along) held[static_cast<std::size_t>(3 * b + axis)] = 1;
    }
    held[static_cast<std::size_t>(3 * c + swing)] = 1;
  }
  std::vector<int> free;
  for (Eigen::Index i = 0; i < shell.size(); ++i)
    if (!held[static_cast<std::size_t>(i)]) free.push_back(static_cast<int>(i));
  return free;
}

void align_moments(Eigen::VectorXd& shell, const Eigen::VectorXd& reference) {
  const Eigen::Index vertex_count = shell.size() / 3;
  const auto points =
      Eigen::Map<Eigen::Matrix<double, 3, Eigen::Dynamic>>(shell.data(), 3, vertex_count);
  const auto targets =
      Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>>(reference.data(), 3, vertex_count);
  const Eigen::Vector3d centre = points.rowwise().mean();
  const Eigen::Vector3d target_centre = targets.rowwise().mean();
  // Step 1: the proper rotation R maximising sum (r_v - r_c) . R (x_v - c) (Kabsch).
  const Eigen::Matrix3d covariance =
      (targets.colwise() - target_centre) * (points.colwise() - centre).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance,
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d correction = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) correction(2, 2) = -1.0;
  const Eigen::Matrix3d rotation = svd.matrixU() * correction * svd.matrixV().transpose();
  // Step 2: y_v = R (x_v - c) + r_c.
  for (Eigen::Index v = 0; v < vertex_count; ++v)
    shell.segment<3>(3 * v) = rotation * (points.col(v) - centre) + target_centre;
}

Eigen::Matrix<double, 6, 1> moment_residual(const Eigen::VectorXd& shell,
                                            const Eigen::VectorXd& reference) {
  const Eigen::Index vertex_count = shell.size() / 3;
  Eigen::Vector3d target_centre = Eigen::Vector3d::Zero();
  for (Eigen::Index v = 0; v < vertex_count; ++v) target_centre += vertex(reference, v);
  target_centre /= static_cast<double>(vertex_count);
  Eigen::Matrix<double, 6, 1> residual = Eigen::Matrix<double, 6, 1>::Zero();
  for (Eigen::Index v = 0; v < vertex_count; ++v) {
    residual.head<3>() += vertex(shell, v) - vertex(reference, v);
    residual.tail<3>() += (vertex(reference, v) - target_centre).cross(vertex(shell, v));
  }
  return residual;
}

}  // namespace shellspline::geodesic
