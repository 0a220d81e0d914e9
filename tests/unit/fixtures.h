#pragma once
// Meshes built in code for the unit tests.

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <vector>

#include "mesh/topology.h"

namespace shellspline::test {

/// A mesh as flat arrays.
struct TestMesh {
  std::vector<double> positions;     ///< #V*3
  std::vector<std::uint32_t> faces;  ///< #F*3
  mesh::Topology topology() const;
};

/// Regular tetrahedron with outward orientation (closed).
TestMesh tetrahedron();
/// Unit cube, two triangles per side, outward (closed).
TestMesh cube();
/// A flat strip of `cells` unit squares along x, two triangles each, in the plane z = 0 (open).
TestMesh flat_strip(int cells);
/// The strip folded by `angle` about the line x = cells / 2 (an interior edge).
TestMesh folded_strip(int cells, double angle);
/// An icosphere-like closed mesh: the octahedral sphere with `n` segments per octant edge.
TestMesh sphere(int n);
/// A grid of nx by ny squares over [0,1]^2, z from a smooth bump (open, curved).
TestMesh bumpy_grid(int nx, int ny);

/// Positions moved by independent uniform noise of size `amplitude`.
/// The positions as one vector (#V*3).
Eigen::VectorXd as_vector(const std::vector<double>& values);
/// n standard normal numbers.
Eigen::VectorXd random_vector(Eigen::Index n, std::mt19937& rng);
std::vector<double> perturbed(const std::vector<double>& positions, double amplitude,
                              std::mt19937& rng);
/// Positions rotated by a random rotation and shifted by a random translation.
std::vector<double> random_rigid_motion(const std::vector<double>& positions, std::mt19937& rng);

}  // namespace shellspline::test
