// The discrete-shells energy: element Hessians and all six derivatives of W against central
// differences, zero on rigid motions, the kernel of W_,22 at (s, s), determinism over thread
// counts and the CPU and OpenCL paths agreeing.

#include <omp.h>
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "cl/element_shim.h"
#include "fixtures.h"
#include "shells/shell_energy.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_hessians.h"
SHELLSPLINE_ELEMENT_HEADER_END

using namespace shellspline;
using element::double3;

namespace {

using test::as_vector;

double relative_error(const Eigen::MatrixXd& approximate, const Eigen::MatrixXd& exact) {
  return (approximate - exact).norm() / exact.norm();
}

/// Central-difference Jacobian of f: R^n -> R^m at x.
template <typename F>
Eigen::MatrixXd numeric_jacobian(const F& f, const Eigen::VectorXd& x, double h = 1e-6) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd jacobian(f0.size(), x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    Eigen::VectorXd plus = x, minus = x;
    plus[i] += h;
    minus[i] -= h;
    jacobian.col(i) = (f(plus) - f(minus)) / (2 * h);
  }
  return jacobian;
}

double3 point(const Eigen::VectorXd& x, int vertex) {
  return {x[3 * vertex], x[3 * vertex + 1], x[3 * vertex + 2]};
}

Eigen::VectorXd stack3(std::initializer_list<double3> vectors) {
  Eigen::VectorXd out(3 * static_cast<Eigen::Index>(vectors.size()));
  int i = 0;
  for (const double3& v : vectors) {
    out[i++] = v.x;
    out[i++] = v.y;
    out[i++] = v.z;
  }
  return out;
}

Eigen::MatrixXd row_major(const double* values, int n) {
  Eigen::MatrixXd m(n, n);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) m(r, c) = values[n * r + c];
  return m;
}

shells::ShellParameters test_parameters() {
  return {1.0, 0.7, 0.3};
}

}  // namespace

TEST_CASE("element Hessians match differences of the element gradients", "[energy][derivatives]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd x(12);
    for (int i = 0; i < 12; ++i) x[i] = u(rng);
    const auto angle_gradient = [](const Eigen::VectorXd& y) {
      double3 g[4];
      element::ss_dihedral_angle_gradient(point(y, 0), point(y, 1), point(y, 2), point(y, 3), &g[0],
                                          &g[1], &g[2], &g[3]);
      return stack3({g[0], g[1], g[2], g[3]});
    };
    double h[144];
    element::ss_dihedral_angle_hessian(point(x, 0), point(x, 1), point(x, 2), point(x, 3), h);
    CHECK(relative_error(numeric_jacobian(angle_gradient, x), row_major(h, 12)) < 1e-7);

    const Eigen::VectorXd x9 = x.head(9);
    const auto area_gradient = [](const Eigen::VectorXd& y) {
      double3 g[3];
      element::ss_triangle_area_gradient(point(y, 0), point(y, 1), point(y, 2), &g[0], &g[1],
                                         &g[2]);
      return stack3({g[0], g[1], g[2]});
    };
    double ha[81];
    element::ss_triangle_area_hessian(point(x, 0), point(x, 1), point(x, 2), ha);
    CHECK(relative_error(numeric_jacobian(area_gradient, x9), row_major(ha, 9)) < 1e-7);

    const Eigen::VectorXd x6 = x.head(6);
    const auto length_gradient = [](const Eigen::VectorXd& y) {
      double3 g[2];
      element::ss_edge_length_gradient(point(y, 0), point(y, 1), &g[0], &g[1]);
      return stack3({g[0], g[1]});
    };
    double block[9];
    element::ss_edge_length_hessian_block(point(x, 0), point(x, 1), block);
    Eigen::MatrixXd hl(6, 6);
    const Eigen::MatrixXd b = row_major(block, 3);
    hl << b, -b, -b, b;
    CHECK(relative_error(numeric_jacobian(length_gradient, x6), hl) < 1e-7);
  }
}

TEST_CASE("all six derivatives of W match central differences", "[energy][derivatives]") {
  std::mt19937 rng(17);
  for (const test::TestMesh& mesh : {test::sphere(3), test::bumpy_grid(4, 3)}) {
    const mesh::Topology topology = mesh.topology();
    const shells::DiscreteShellsEnergy energy(topology, test_parameters(),
                                              opencl::Runtime::instance(), false);
    const Eigen::VectorXd s = as_vector(test::perturbed(mesh.positions, 0.05, rng));
    const Eigen::VectorXd t = as_vector(test::perturbed(mesh.positions, 0.15, rng));
    shells::EnergyEvaluation at;
    energy.evaluate(s, t, shells::part_all, at);
    CHECK(at.value == Approx(energy.value(s, t)).epsilon(1e-14));
    CHECK(at.value > 0.0);

    const auto value_in_s = [&](const Eigen::VectorXd& y) {
      return Eigen::VectorXd::Constant(1, energy.value(y, t));
    };
    const auto value_in_t = [&](const Eigen::VectorXd& y) {
      return Eigen::VectorXd::Constant(1, energy.value(s, y));
    };
    const auto gradient = [&](const Eigen::VectorXd& first, const Eigen::VectorXd& second,
                              int which) {
      shells::EnergyEvaluation e;
      energy.evaluate(first, second, shells::part_gradients, e);
      return which == 1 ? e.gradient_1 : e.gradient_2;
    };
    const Eigen::MatrixXd g1 = at.gradient_1.transpose();
    const Eigen::MatrixXd g2 = at.gradient_2.transpose();
    CHECK(relative_error(numeric_jacobian(value_in_s, s), g1) < 1e-6);
    CHECK(relative_error(numeric_jacobian(value_in_t, t), g2) < 1e-6);

    const Eigen::MatrixXd h11 = shells::symmetric_from_lower(at.hessian_11);
    const Eigen::MatrixXd h22 = shells::symmetric_from_lower(at.hessian_22);
    const Eigen::MatrixXd h12 = at.hessian_12;
    CHECK(relative_error(
              numeric_jacobian([&](const Eigen::VectorXd& y) { return gradient(y, t, 1); }, s),
              h11) < 1e-6);
    CHECK(relative_error(
              numeric_jacobian([&](const Eigen::VectorXd& y) { return gradient(s, y, 2); }, t),
              h22) < 1e-6);
    // W_,12: rows s, columns t, i.e. d(W_,1)/dt; W_,21 = d(W_,2)/ds is its transpose.
    CHECK(relative_error(
              numeric_jacobian([&](const Eigen::VectorXd& y) { return gradient(s, y, 1); }, t),
              h12) < 1e-6);
    CHECK(relative_error(
              numeric_jacobian([&](const Eigen::VectorXd& y) { return gradient(y, t, 2); }, s),
              h12.transpose()) < 1e-6);
  }
}

TEST_CASE("the bending term sees the wrapped angle difference", "[energy]") {
  // Folding by 3.0 and by -3.0 differs by 6 rad unwrapped, by 2 pi - 6 rad on the circle.
  const test::TestMesh a = test::folded_strip(2, 3.0);
  const test::TestMesh b = test::folded_strip(2, -3.0);
  const mesh::Topology topology = a.topology();
  const shells::DiscreteShellsEnergy energy(topology, {0.0, 0.0, 1.0}, opencl::Runtime::instance(),
                                            false);
  // The hinge edge (length 1, two unit triangles of area 1/2): l^2 delta^2 / d with d = 1/3.
  const double delta = 2 * M_PI - 6.0;
  CHECK(energy.value(as_vector(a.positions), as_vector(b.positions)) ==
        Approx(3.0 * delta * delta).epsilon(1e-12));
}

TEST_CASE("W vanishes on equal shells and on rigid motions", "[energy]") {
  std::mt19937 rng(23);
  for (const test::TestMesh& mesh : {test::sphere(4), test::bumpy_grid(5, 4)}) {
    const mesh::Topology topology = mesh.topology();
    const shells::DiscreteShellsEnergy energy(topology, test_parameters(),
                                              opencl::Runtime::instance(), false);
    const Eigen::VectorXd s = as_vector(test::perturbed(mesh.positions, 0.05, rng));
    CHECK(energy.value(s, s) == 0.0);
    for (int trial = 0; trial < 5; ++trial) {
      const std::vector<double> raw(s.data(), s.data() + s.size());
      const Eigen::VectorXd moved = as_vector(test::random_rigid_motion(raw, rng));
      CHECK(std::abs(energy.value(s, moved)) < 1e-20);
      CHECK(std::abs(energy.value(moved, s)) < 1e-20);
    }
  }
}

TEST_CASE("W_,22 at (s, s) is symmetric positive semidefinite with a 6-dimensional kernel",
          "[energy]") {
  std::mt19937 rng(29);
  const test::TestMesh mesh = test::sphere(2);
  const mesh::Topology topology = mesh.topology();
  const shells::DiscreteShellsEnergy energy(topology, {1.0, 1.0, 1e-3}, opencl::Runtime::instance(),
                                            false);
  const Eigen::VectorXd s = as_vector(test::perturbed(mesh.positions, 0.02, rng));
  shells::EnergyEvaluation at;
  energy.evaluate(s, s, shells::part_hessian_22 | shells::part_hessian_11, at);
  const Eigen::MatrixXd h = shells::symmetric_from_lower(at.hessian_22);
  CHECK((h - h.transpose()).norm() == 0.0);
  // At (s, s) both blocks are the metric: W_,11 = W_,22.
  CHECK(relative_error(shells::symmetric_from_lower(at.hessian_11), h) < 1e-12);
  const Eigen::VectorXd eigenvalues =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(h).eigenvalues();
  const double largest = eigenvalues.maxCoeff();
  int kernel = 0;
  for (Eigen::Index i = 0; i < eigenvalues.size(); ++i) {
    CHECK(eigenvalues[i] > -1e-12 * largest);
    if (eigenvalues[i] < 1e-10 * largest) ++kernel;
  }
  CHECK(kernel == 6);
}

TEST_CASE("assembly gives the same bits for 1 and 2 threads", "[energy][determinism]") {
  std::mt19937 rng(31);
  const test::TestMesh mesh = test::sphere(10);
  const mesh::Topology topology = mesh.topology();
  const shells::DiscreteShellsEnergy energy(topology, test_parameters(),
                                            opencl::Runtime::instance(), false);
  const Eigen::VectorXd s = as_vector(test::perturbed(mesh.positions, 0.02, rng));
  const Eigen::VectorXd t = as_vector(test::perturbed(mesh.positions, 0.1, rng));
  const int threads = omp_get_max_threads();
  shells::EnergyEvaluation one, two;
  omp_set_num_threads(1);
  energy.evaluate(s, t, shells::part_all, one);
  omp_set_num_threads(2);
  energy.evaluate(s, t, shells::part_all, two);
  omp_set_num_threads(threads);
  CHECK(one.value == two.value);
  CHECK(one.gradient_1 == two.gradient_1);
  CHECK(one.gradient_2 == two.gradient_2);
  const auto same = [](const Eigen::SparseMatrix<double>& a, const Eigen::SparseMatrix<double>& b) {
    return std::equal(a.valuePtr(), a.valuePtr() + a.nonZeros(), b.valuePtr());
  };
  CHECK(same(one.hessian_11, two.hessian_11));
  CHECK(same(one.hessian_22, two.hessian_22));
  CHECK(same(one.hessian_12, two.hessian_12));
}

TEST_CASE("CPU and OpenCL energy paths agree", "[energy][opencl]") {
  if (!opencl::Runtime::instance().uses_opencl()) {
    WARN("no OpenCL device: only the CPU path was tested");
    return;
  }
  std::mt19937 rng(37);
  // The 90 by 90 grid has colour classes of thousands of elements: launches that size crashed
  // PoCL's work-group functions when it chose the work-group size itself.
  for (const test::TestMesh& mesh :
       {test::sphere(6), test::bumpy_grid(7, 6), test::bumpy_grid(90, 90)}) {
    const mesh::Topology topology = mesh.topology();
    const shells::DiscreteShellsEnergy cpu(topology, test_parameters(), opencl::Runtime::instance(),
                                           false);
    const shells::DiscreteShellsEnergy gpu(topology, test_parameters(), opencl::Runtime::instance(),
                                           true);
    const Eigen::VectorXd s = as_vector(test::perturbed(mesh.positions, 0.02, rng));
    const Eigen::VectorXd t = as_vector(test::perturbed(mesh.positions, 0.1, rng));
    shells::EnergyEvaluation a, b;
    cpu.evaluate(s, t, shells::part_all, a);
    gpu.evaluate(s, t, shells::part_all, b);
    CHECK(b.value == Approx(a.value).epsilon(1e-12));
    CHECK(gpu.value(s, t) == Approx(a.value).epsilon(1e-12));
    CHECK((b.gradient_1 - a.gradient_1).norm() <= 1e-12 * a.gradient_1.norm());
    CHECK((b.gradient_2 - a.gradient_2).norm() <= 1e-12 * a.gradient_2.norm());
    CHECK((b.hessian_11 - a.hessian_11).norm() <= 1e-12 * a.hessian_11.norm());
    CHECK((b.hessian_22 - a.hessian_22).norm() <= 1e-12 * a.hessian_22.norm());
    CHECK((b.hessian_12 - a.hessian_12).norm() <= 1e-12 * a.hessian_12.norm());
  }
}

TEST_CASE("the Euclidean energy and its derivatives", "[energy]") {
  const shells::EuclideanEnergy energy(6);
  Eigen::VectorXd s(6), t(6);
  s << 1, 2, 3, 4, 5, 6;
  t << 0, 2, 1, 4, 4, 9;
  shells::EnergyEvaluation e;
  energy.evaluate(s, t, shells::part_all, e);
  CHECK(e.value == 1 + 4 + 1 + 9);
  CHECK(e.gradient_1 == 2 * (s - t));
  CHECK(e.gradient_2 == -2 * (s - t));
  CHECK(Eigen::MatrixXd(e.hessian_11) == 2 * Eigen::MatrixXd::Identity(6, 6));
  CHECK(Eigen::MatrixXd(e.hessian_12) == -2 * Eigen::MatrixXd::Identity(6, 6));
}
