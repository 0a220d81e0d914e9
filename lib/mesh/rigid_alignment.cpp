#include "mesh/rigid_alignment.h"

#include <Eigen/Dense>

#include <cassert>

namespace shellspline::mesh {

RigidMotion best_rigid_motion(const std::vector<double>& source,
                              const std::vector<double>& target) {
  assert(source.size() == target.size() && source.size() % 3 == 0);
  using Points = Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>>;
  const auto count = static_cast<Eigen::Index>(source.size() / 3);
  RigidMotion motion;
  if (count == 0) return motion;
  const Points x(source.data(), 3, count);
  const Points y(target.data(), 3, count);

  // Step 1: centroids; the optimal translation maps one onto the other.
  const Eigen::Vector3d x_mean = x.rowwise().mean();
  const Eigen::Vector3d y_mean = y.rowwise().mean();

  // Step 2: cross-covariance of the centred points, H = sum (x - x_mean)(y - y_mean)^T.
  const Eigen::Matrix3d h = (x.colwise() - x_mean) * (y.colwise() - y_mean).transpose();

  // Step 3: R = V diag(1, 1, d) U^T with H = U S V^T; d = -1 flips the axis of the smallest
  // singular value when the best orthogonal map would be a reflection.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double d = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d rotation =
      svd.matrixV() * Eigen::Vector3d(1.0, 1.0, d).asDiagonal() * svd.matrixU().transpose();
  const Eigen::Vector3d translation = y_mean - rotation * x_mean;

  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) motion.rotation[3 * r + c] = rotation(r, c);
    motion.translation[r] = translation(r);
  }
  return motion;
}

void apply_rigid_motion(const RigidMotion& motion, std::vector<double>& positions) {
  const auto& r = motion.rotation;
  const auto& t = motion.translation;
  for (std::size_t v = 0; v < positions.size(); v += 3) {
    const double x = positions[v], y = positions[v + 1], z = positions[v + 2];
    positions[v] = r[0] * x + r[1] * y + r[2] * z + t[0];
    positions[v + 1] = r[3] * x + r[4] * y + r[5] * z + t[1];
    positions[v + 2] = r[6] * x + r[7] * y + r[8] * z + t[2];
  }
}

}  // namespace shellspline::mesh
