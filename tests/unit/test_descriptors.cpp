// LΘA descriptors: exact values on meshes built in code, gradients against finite
// differences, rigid-motion invariance, and the CPU and OpenCL paths agreeing.

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "cl/element_shim.h"
#include "fixtures.h"
#include "shells/descriptors.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_geometry.h"
SHELLSPLINE_ELEMENT_HEADER_END

using namespace shellspline;
using element::double3;

namespace {

shells::Descriptors descriptors_of(const test::TestMesh& mesh, bool use_opencl) {
  const mesh::Topology topology = mesh.topology();
  shells::DescriptorEvaluator evaluator(topology, opencl::Runtime::instance(), use_opencl);
  shells::Descriptors out;
  evaluator.evaluate(mesh.positions, out);
  return out;
}

double3 random_point(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return {u(rng), u(rng), u(rng)};
}

double component(const double3& v, int axis) {
  return axis == 0 ? v.x : axis == 1 ? v.y : v.z;
}

double3 shifted(double3 v, int axis, double h) {
  if (axis == 0) v.x += h;
  if (axis == 1) v.y += h;
  if (axis == 2) v.z += h;
  return v;
}

}  // namespace

TEST_CASE("tetrahedron: equal lengths, areas and convex dihedral angles", "[descriptors]") {
  const shells::Descriptors d = descriptors_of(test::tetrahedron(), false);
  REQUIRE(d.lengths.size() == 6);
  const double side = std::sqrt(8.0);
  const double normal_angle = M_PI - std::acos(1.0 / 3.0);  // pi minus the interior dihedral angle
  for (double l : d.lengths) CHECK(l == Approx(side).epsilon(1e-14));
  for (double a : d.areas) CHECK(a == Approx(std::sqrt(3.0) / 4.0 * 8.0).epsilon(1e-14));
  for (double theta : d.angles) CHECK(theta == Approx(normal_angle).epsilon(1e-14));
}

TEST_CASE("cube: right angles at the cube's edges, zero across the face diagonals",
          "[descriptors]") {
  const test::TestMesh cube = test::cube();
  const shells::Descriptors d = descriptors_of(cube, false);
  REQUIRE(d.lengths.size() == 18);
  int right_angles = 0, flat = 0;
  for (std::size_t e = 0; e < d.angles.size(); ++e) {
    if (std::abs(d.lengths[e] - 1.0) < 1e-14) {
      CHECK(d.angles[e] == Approx(M_PI / 2).epsilon(1e-14));
      ++right_angles;
    } else {
      CHECK(d.lengths[e] == Approx(std::sqrt(2.0)).epsilon(1e-14));
      CHECK(std::abs(d.angles[e]) < 1e-14);
      ++flat;
    }
  }
  CHECK(right_angles == 12);
  CHECK(flat == 6);
  for (double a : d.areas) CHECK(a == Approx(0.5).epsilon(1e-14));
}

TEST_CASE("flat and folded strips: zero, then the fold angle with its sign", "[descriptors]") {
  const shells::Descriptors flat = descriptors_of(test::flat_strip(4), false);
  for (double theta : flat.angles) CHECK(theta == 0.0);
  for (double a : flat.areas) CHECK(a == Approx(0.5).epsilon(1e-14));
  for (const double fold : {0.3, -0.7, 2.5, -3.0}) {
    const test::TestMesh strip = test::folded_strip(4, fold);
    const mesh::Topology topology = strip.topology();
    const shells::Descriptors d = descriptors_of(strip, false);
    int hinge_edges = 0;
    for (std::size_t e = 0; e < topology.edge_count(); ++e) {
      const auto i = topology.edge_vertices[2 * e], j = topology.edge_vertices[2 * e + 1];
      const bool on_hinge = strip.positions[3 * i] == 2.0 && strip.positions[3 * j] == 2.0;
      if (topology.is_boundary_edge(e)) {
        CHECK(d.angles[e] == 0.0);
      } else if (on_hinge) {
        // Folding the +x half up (towards the normals +z) makes the surface concave.
        CHECK(d.angles[e] == Approx(-fold).epsilon(1e-12));
        ++hinge_edges;
      } else {
        CHECK(std::abs(d.angles[e]) < 1e-12);
      }
    }
    CHECK(hinge_edges == 1);
  }
}

TEST_CASE("descriptors are invariant under rigid motions", "[descriptors]") {
  std::mt19937 rng(7);
  test::TestMesh mesh = test::bumpy_grid(6, 5);
  const shells::Descriptors before = descriptors_of(mesh, false);
  mesh.positions = test::random_rigid_motion(mesh.positions, rng);
  const shells::Descriptors after = descriptors_of(mesh, false);
  for (std::size_t e = 0; e < before.lengths.size(); ++e) {
    CHECK(after.lengths[e] == Approx(before.lengths[e]).epsilon(1e-12));
    CHECK(after.angles[e] == Approx(before.angles[e]).margin(1e-12));
  }
  for (std::size_t f = 0; f < before.areas.size(); ++f)
    CHECK(after.areas[f] == Approx(before.areas[f]).epsilon(1e-12));
}

TEST_CASE("CPU and OpenCL descriptor paths agree", "[descriptors][opencl]") {
  if (!opencl::Runtime::instance().uses_opencl()) {
    WARN("no OpenCL device: only the CPU path was tested");
    return;
  }
  std::mt19937 rng(3);
  for (const test::TestMesh& base : {test::sphere(6), test::bumpy_grid(9, 7), test::cube()}) {
    test::TestMesh mesh = base;
    mesh.positions = test::perturbed(mesh.positions, 0.01, rng);
    const shells::Descriptors cpu = descriptors_of(mesh, false);
    const shells::Descriptors gpu = descriptors_of(mesh, true);
    for (std::size_t e = 0; e < cpu.lengths.size(); ++e) {
      CHECK(gpu.lengths[e] == Approx(cpu.lengths[e]).epsilon(1e-13));
      CHECK(gpu.angles[e] == Approx(cpu.angles[e]).margin(1e-12));
    }
    for (std::size_t f = 0; f < cpu.areas.size(); ++f)
      CHECK(gpu.areas[f] == Approx(cpu.areas[f]).epsilon(1e-13));
  }
}

TEST_CASE("the vectorised CPU loops give the bits of the element formulas", "[descriptors]") {
  std::mt19937 rng(11);
  // A closed mesh and one with boundary edges (whose angle is 0), both perturbed.
  for (const test::TestMesh& base : {test::sphere(9), test::bumpy_grid(13, 11)}) {
    test::TestMesh mesh = base;
    mesh.positions = test::perturbed(mesh.positions, 0.02, rng);
    const mesh::Topology topology = mesh.topology();
    const shells::Descriptors d = descriptors_of(mesh, false);
    std::vector<double> lengths(topology.edge_count()), angles(topology.edge_count());
    std::vector<double> areas(topology.face_count());
    for (element::uint e = 0; e < topology.edge_count(); ++e)
      element::ss_edge_descriptors(e, mesh.positions.data(), topology.bending_stencils.data(),
                                   lengths.data(), angles.data());
    for (element::uint f = 0; f < topology.face_count(); ++f)
      element::ss_face_area(f, mesh.positions.data(), topology.faces.data(), areas.data());
    CHECK(d.lengths == lengths);
    CHECK(d.angles == angles);
    CHECK(d.areas == areas);
  }
}

TEST_CASE("unwrapping moves by whole turns, and only past +-pi", "[descriptors]") {
  std::vector<double> previous = {0.0, 0.0, 0.0, 10.0, -0.0};
  std::vector<double> angles = {M_PI, -M_PI, 7.0, -3.0, -0.0};
  shells::unwrap_angles(angles, previous);
  CHECK(angles[0] == M_PI);
  CHECK(angles[1] == -M_PI);
  CHECK(angles[2] == 7.0 - 2.0 * M_PI);
  CHECK(angles[3] == -3.0 + 2.0 * (2.0 * M_PI));
  CHECK(std::signbit(angles[4]));
}

TEST_CASE("unwrapping keeps an angle continuous through +-pi", "[descriptors]") {
  std::vector<double> previous = {3.1, -3.1, 0.5};
  std::vector<double> angles = {-3.1, 3.1, 0.6};
  shells::unwrap_angles(angles, previous);
  CHECK(angles[0] == Approx(-3.1 + 2 * M_PI));
  CHECK(angles[1] == Approx(3.1 - 2 * M_PI));
  CHECK(angles[2] == Approx(0.6));
}

TEST_CASE("element gradients match central differences", "[descriptors][derivatives]") {
  std::mt19937 rng(11);
  const double h = 1e-6;
  for (int trial = 0; trial < 20; ++trial) {
    double3 x[4] = {random_point(rng), random_point(rng), random_point(rng), random_point(rng)};
    double3 g[4];
    element::ss_dihedral_angle_gradient(x[0], x[1], x[2], x[3], &g[0], &g[1], &g[2], &g[3]);
    double3 ga[3];
    element::ss_triangle_area_gradient(x[0], x[1], x[2], &ga[0], &ga[1], &ga[2]);
    double3 gl[2];
    element::ss_edge_length_gradient(x[0], x[1], &gl[0], &gl[1]);
    for (int v = 0; v < 4; ++v)
      for (int axis = 0; axis < 3; ++axis) {
        double3 plus[4] = {x[0], x[1], x[2], x[3]}, minus[4] = {x[0], x[1], x[2], x[3]};
        plus[v] = shifted(plus[v], axis, h);
        minus[v] = shifted(minus[v], axis, -h);
        const double angle_fd =
            (element::ss_dihedral_angle(plus[0], plus[1], plus[2], plus[3]) -
             element::ss_dihedral_angle(minus[0], minus[1], minus[2], minus[3])) /
            (2 * h);
        CHECK(component(g[v], axis) == Approx(angle_fd).epsilon(1e-6).margin(1e-8));
        if (v < 3) {
          const double area_fd = (element::ss_triangle_area(plus[0], plus[1], plus[2]) -
                                  element::ss_triangle_area(minus[0], minus[1], minus[2])) /
                                 (2 * h);
          CHECK(component(ga[v], axis) == Approx(area_fd).epsilon(1e-6).margin(1e-8));
        }
        if (v < 2) {
          const double length_fd = (element::ss_edge_length(plus[0], plus[1]) -
                                    element::ss_edge_length(minus[0], minus[1])) /
                                   (2 * h);
          CHECK(component(gl[v], axis) == Approx(length_fd).epsilon(1e-6).margin(1e-8));
        }
      }
  }
}

TEST_CASE("ss_atan2 is within 2 ulp of atan2, signs of zeros included", "[descriptors]") {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-40, 40);
  double worst_ulps = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    const double y = std::ldexp(unit(rng), trial % 2 ? exponent(rng) : 0);
    const double x = std::ldexp(unit(rng), trial % 3 ? exponent(rng) : 0);
    const long double exact = std::atan2(static_cast<long double>(y), static_cast<long double>(x));
    const double ulp = std::nextafter(std::abs(static_cast<double>(exact)), INFINITY) -
                       std::abs(static_cast<double>(exact));
    const double ulps = static_cast<double>(
        std::abs(static_cast<long double>(element::ss_atan2(y, x)) - exact) / ulp);
    worst_ulps = std::max(worst_ulps, ulps);
  }
  CHECK(worst_ulps <= 2.0);
  const double zero = 0.0;
  for (const double y : {zero, -zero, 1.0, -1.0, 1e-300, -2.5})
    for (const double x : {zero, -zero, 1.0, -1.0, 1e-300, -3e200}) {
      INFO("atan2(" << y << ", " << x << ")");
      const double ours = element::ss_atan2(y, x);
      const double reference = std::atan2(y, x);
      CHECK(ours == Approx(reference).epsilon(4.5e-16).margin(1e-300));
      CHECK(std::signbit(ours) == std::signbit(reference));
    }
}
