#include "fixtures.h"

#include <cmath>

#include "mesh/synthetic.h"

namespace shellspline::test {

mesh::Topology TestMesh::topology() const {
  return mesh::build_topology(positions.size() / 3, faces, "test mesh");
}

TestMesh tetrahedron() {
  return {{1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1}, {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2}};
}

TestMesh cube() {
  TestMesh mesh;
  for (int v = 0; v < 8; ++v)
    mesh.positions.insert(mesh.positions.end(),
                          {double(v & 1), double((v >> 1) & 1), double((v >> 2) & 1)});
  // Each side as a quad (a, b, c, d) counterclockwise seen from outside.
  const std::uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads)
    mesh.faces.insert(mesh.faces.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  return mesh;
}

TestMesh flat_strip(int cells) {
  TestMesh mesh;
  for (int x = 0; x <= cells; ++x)
    for (int y = 0; y <= 1; ++y)
      mesh.positions.insert(mesh.positions.end(), {double(x), double(y), 0.0});
  for (int x = 0; x < cells; ++x) {
    const auto a = std::uint32_t(2 * x), b = std::uint32_t(2 * x + 2), c = std::uint32_t(2 * x + 3),
               d = std::uint32_t(2 * x + 1);
    mesh.faces.insert(mesh.faces.end(), {a, b, c, a, c, d});
  }
  return mesh;
}

TestMesh folded_strip(int cells, double angle) {
  TestMesh mesh = flat_strip(cells);
  const double hinge = cells / 2;
  for (std::size_t v = 0; v < mesh.positions.size() / 3; ++v) {
    const double x = mesh.positions[3 * v] - hinge;
    if (x <= 0) continue;
    mesh.positions[3 * v] = hinge + x * std::cos(angle);
    mesh.positions[3 * v + 2] = x * std::sin(angle);
  }
  return mesh;
}

TestMesh sphere(int n) {
  const mesh::KeyframeSet set = mesh::ellipsoid_keyframes(n);
  return {set.poses[1], set.faces};
}

TestMesh bumpy_grid(int nx, int ny) {
  TestMesh mesh;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = double(i) / nx, y = double(j) / ny;
      mesh.positions.insert(mesh.positions.end(),
                            {x, y, 0.3 * std::sin(3.0 * x) * std::cos(2.0 * y) + 0.1 * x * y});
    }
  const auto at = [&](int i, int j) { return std::uint32_t(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      mesh.faces.insert(mesh.faces.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j),
                                           at(i + 1, j + 1), at(i, j + 1)});
  return mesh;
}

Eigen::VectorXd as_vector(const std::vector<double>& values) {
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

Eigen::VectorXd random_vector(Eigen::Index n, std::mt19937& rng) {
  std::normal_distribution<double> gauss;
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = gauss(rng);
  return v;
}

std::vector<double> perturbed(const std::vector<double>& positions, double amplitude,
                              std::mt19937& rng) {
  std::uniform_real_distribution<double> noise(-amplitude, amplitude);
  std::vector<double> out = positions;
  for (double& value : out) value += noise(rng);
  return out;
}

std::vector<double> random_rigid_motion(const std::vector<double>& positions, std::mt19937& rng) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  // A random unit quaternion gives a uniformly random rotation.
  double q[4];
  double norm = 0;
  for (double& c : q) {
    c = gauss(rng);
    norm += c * c;
  }
  norm = std::sqrt(norm);
  for (double& c : q) c /= norm;
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  const double shift[3] = {gauss(rng), gauss(rng), gauss(rng)};
  std::vector<double> out(positions.size());
  for (std::size_t v = 0; v < positions.size() / 3; ++v)
    for (int a = 0; a < 3; ++a)
      out[3 * v + a] = r[a][0] * positions[3 * v] + r[a][1] * positions[3 * v + 1] +
                       r[a][2] * positions[3 * v + 2] + shift[a];
  return out;
}

}  // namespace shellspline::test
