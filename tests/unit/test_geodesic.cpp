// Newton, discrete geodesics and midpoints: exact answers with the Euclidean energy, the
// discrete-shells energy's geodesics (energy decreasing in K, midpoint of (a, a)), the rigid
// gauge (moments hold, energy unchanged, full gradient zero) and the warm start.

#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "fixtures.h"
#include "geodesic/discrete_geodesic.h"
#include "geodesic/rigid_gauge.h"
#include "geodesic/warm_start.h"
#include "shells/shell_energy.h"

using namespace shellspline;

namespace {

using test::as_vector;
using test::random_vector;

/// Separable Rosenbrock functions in pairs: indefinite Hessians on the way to (1, ..., 1).
class Rosenbrock final : public solve::NewtonProblem {
 public:
  double value(const Eigen::VectorXd& x) override {
    double f = 0;
    for (Eigen::Index i = 0; i < x.size(); i += 2)
      f += 100 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1 - x[i], 2);
    return f;
  }
  double derivatives(const Eigen::VectorXd& x, Eigen::VectorXd& g,
                     Eigen::SparseMatrix<double>& h) override {
    g.resize(x.size());
    std::vector<Eigen::Triplet<double>> entries;
    for (Eigen::Index i = 0; i < x.size(); i += 2) {
      const double a = x[i], b = x[i + 1];
      g[i] = -400 * a * (b - a * a) - 2 * (1 - a);
      g[i + 1] = 200 * (b - a * a);
      entries.emplace_back(i, i, 1200 * a * a - 400 * b + 2);
      entries.emplace_back(i + 1, i, -400 * a);
      entries.emplace_back(i + 1, i + 1, 200.0);
    }
    h.resize(x.size(), x.size());
    h.setFromTriplets(entries.begin(), entries.end());
    return value(x);
  }
};

/// The full gradient of E_K over every coordinate of the interior shells.
Eigen::VectorXd path_gradient(const shells::DeformationEnergy& energy,
                              const std::vector<Eigen::VectorXd>& path) {
  const std::size_t steps = path.size() - 1;
  Eigen::VectorXd gradient =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(energy.dimension() * (steps - 1)));
  shells::EnergyEvaluation e;
  for (std::size_t k = 1; k < steps; ++k) {
    const auto n = static_cast<Eigen::Index>(energy.dimension());
    energy.evaluate(path[k - 1], path[k], shells::part_gradient_2, e);
    gradient.segment(n * static_cast<Eigen::Index>(k - 1), n) +=
        static_cast<double>(steps) * e.gradient_2;
    energy.evaluate(path[k], path[k + 1], shells::part_gradient_1, e);
    gradient.segment(n * static_cast<Eigen::Index>(k - 1), n) +=
        static_cast<double>(steps) * e.gradient_1;
  }
  return gradient;
}

}  // namespace

TEST_CASE("Newton converges on Rosenbrock functions through indefinite Hessians", "[newton]") {
  Rosenbrock problem;
  Eigen::VectorXd x(6);
  x << -1.2, 1.0, 0.5, -0.5, 2.0, 3.0;
  solve::NewtonSolver solver;
  solve::NewtonOptions options;
  options.tolerance = 1e-12;
  const solve::NewtonReport report = solver.minimize(problem, x, options);
  CHECK(report.converged);
  CHECK(report.iterations < 60);
  CHECK((x - Eigen::VectorXd::Ones(6)).norm() < 1e-8);
  CHECK(report.gradient_norm <= 1e-12 * report.initial_gradient_norm);
}

TEST_CASE("Newton reports the iteration limit", "[newton]") {
  Rosenbrock problem;
  Eigen::VectorXd x(2);
  x << -1.2, 1.0;
  solve::NewtonSolver solver;
  solve::NewtonOptions options;
  options.max_iterations = 2;
  const solve::NewtonReport report = solver.minimize(problem, x, options);
  CHECK_FALSE(report.converged);
  CHECK(report.iterations == 2);
  CHECK(report.stop_reason == "iteration limit");
  CHECK(report.value == Approx(problem.value(x)));
}

TEST_CASE("with the Euclidean energy the discrete geodesic is the straight line", "[geodesic]") {
  std::mt19937 rng(41);
  const shells::EuclideanEnergy energy(30);
  const Eigen::VectorXd a = random_vector(30, rng), b = random_vector(30, rng);
  for (const bool masked : {false, true}) {
    const std::vector<std::uint32_t> fixed =
        masked ? std::vector<std::uint32_t>{1, 4, 7} : std::vector<std::uint32_t>{};
    std::vector<Eigen::VectorXd> line = geodesic::linear_path(a, b, 6);
    std::vector<Eigen::VectorXd> guess = line;
    for (Eigen::VectorXd& shell : guess) {
      const Eigen::VectorXd noise = random_vector(30, rng);
      for (Eigen::Index i = 0; i < 30; ++i)
        if (!masked || (i / 3 != 1 && i / 3 != 4 && i / 3 != 7)) shell[i] += noise[i];
    }
    for (const auto solver :
         {solve::NewtonLinearSolver::direct, solve::NewtonLinearSolver::block_cg}) {
      solve::NewtonOptions options;
      options.linear_solver = solver;
      options.tolerance = 1e-13;
      const geodesic::GeodesicSolution solution =
          geodesic::discrete_geodesic(energy, a, b, guess, fixed, options);
      REQUIRE(solution.report.converged);
      // A quadratic: one exact Newton step.
      if (solver == solve::NewtonLinearSolver::direct) CHECK(solution.report.iterations == 1);
      for (int k = 1; k < 6; ++k)
        CHECK((solution.shells[static_cast<std::size_t>(k)] - line[static_cast<std::size_t>(k - 1)])
                  .norm() < 1e-12 * a.norm());
      CHECK(solution.path_energy == Approx((b - a).squaredNorm()).epsilon(1e-12));
    }
  }
}

TEST_CASE("the Euclidean midpoint is the average, and its Hessian solve is exact", "[geodesic]") {
  std::mt19937 rng(43);
  const shells::EuclideanEnergy energy(12);
  const Eigen::VectorXd a = random_vector(12, rng), b = random_vector(12, rng);
  geodesic::MidpointSolver midpoint(energy, {});
  Eigen::VectorXd s = random_vector(12, rng);
  CHECK(midpoint.solve(a, b, s).converged);
  CHECK((s - 0.5 * (a + b)).norm() < 1e-13);
  REQUIRE(midpoint.factorize(a, b, s));
  const Eigen::VectorXd rhs = random_vector(12, rng);
  CHECK((midpoint.solve_hessian(rhs) - rhs / 4.0).norm() < 1e-13);  // A = 2 I + 2 I
}

TEST_CASE("discrete geodesic energy decreases as K grows", "[geodesic]") {
  const test::TestMesh a = test::folded_strip(4, 0.2);
  const test::TestMesh b = test::folded_strip(4, 1.6);
  const mesh::Topology topology = a.topology();
  const shells::DiscreteShellsEnergy energy(topology, {1.0, 1.0, 1e-2}, opencl::Runtime::instance(),
                                            false);
  const Eigen::VectorXd sa = as_vector(a.positions), sb = as_vector(b.positions);
  double previous = std::numeric_limits<double>::infinity();
  for (const int steps : {2, 4, 8}) {
    solve::NewtonOptions options;
    options.tolerance = 1e-10;
    const geodesic::GeodesicSolution solution = geodesic::discrete_geodesic(
        energy, sa, sb, geodesic::rotation_interpolated_path(topology, sa, sb, steps, {}), {},
        options);
    REQUIRE(solution.report.converged);
    CHECK(solution.path_energy < previous);
    CHECK(solution.path_energy > 0.0);
    previous = solution.path_energy;
  }
}

TEST_CASE("rigid gauge: moments hold, the energy is unchanged and the full gradient vanishes",
          "[geodesic]") {
  std::mt19937 rng(47);
  const test::TestMesh mesh = test::sphere(3);
  const mesh::Topology topology = mesh.topology();
  const shells::DiscreteShellsEnergy energy(topology, {1.0, 1.0, 1e-2}, opencl::Runtime::instance(),
                                            false);
  const Eigen::VectorXd a = as_vector(mesh.positions);
  Eigen::VectorXd b = a;
  for (Eigen::Index v = 0; v < b.size() / 3; ++v) b[3 * v] *= 1.4;  // an ellipsoid
  b = as_vector(test::random_rigid_motion(std::vector<double>(b.data(), b.data() + b.size()), rng));
  const std::vector<Eigen::VectorXd> guess =
      geodesic::rotation_interpolated_path(topology, a, b, 4, {});
  solve::NewtonOptions options;
  options.tolerance = 1e-10;
  const geodesic::GeodesicSolution solution =
      geodesic::discrete_geodesic(energy, a, b, guess, {}, options);
  REQUIRE(solution.report.converged);
  for (std::size_t k = 1; k < 4; ++k)
    CHECK(geodesic::moment_residual(solution.shells[k], guess[k - 1]).norm() < 1e-10 * a.norm());
  // The gradient in every coordinate (also the held ones) vanishes: the gauge only removed
  // rigid motions, to which the energy is blind.
  const Eigen::VectorXd start_gradient = path_gradient(energy, [&] {
    std::vector<Eigen::VectorXd> path = {a};
    path.insert(path.end(), guess.begin(), guess.end());
    path.push_back(b);
    return path;
  }());
  CHECK(path_gradient(energy, solution.shells).norm() < 1e-8 * start_gradient.norm());
  // Aligning a shell rigidly does not change the energy.
  Eigen::VectorXd moved = solution.shells[2];
  geodesic::align_moments(moved, a);
  CHECK(energy.value(solution.shells[1], moved) ==
        Approx(energy.value(solution.shells[1], solution.shells[2])).epsilon(1e-12));
}

TEST_CASE("the midpoint of (a, a) is a", "[geodesic]") {
  std::mt19937 rng(53);
  const test::TestMesh mesh = test::bumpy_grid(5, 4);
  const mesh::Topology topology = mesh.topology();
  const shells::DiscreteShellsEnergy energy(topology, {1.0, 1.0, 1e-2}, opencl::Runtime::instance(),
                                            false);
  const Eigen::VectorXd a = as_vector(mesh.positions);
  for (const bool masked : {false, true}) {
    const std::vector<std::uint32_t> fixed =
        masked ? std::vector<std::uint32_t>{0, 1, 6} : std::vector<std::uint32_t>{};
    Eigen::VectorXd s = as_vector(test::perturbed(mesh.positions, 0.01, rng));
    if (masked)
      for (const std::uint32_t v : fixed) s.segment<3>(3 * v) = a.segment<3>(3 * v);
    geodesic::MidpointSolver midpoint(energy, fixed);
    solve::NewtonOptions options;
    options.tolerance = 1e-12;
    REQUIRE(midpoint.solve(a, a, s, options).converged);
    Eigen::VectorXd aligned = s;
    if (!masked) geodesic::align_moments(aligned, a);
    CHECK((aligned - a).norm() < 1e-9 * a.norm());
    // The Hessian solve with the factorization at the midpoint.
    REQUIRE(midpoint.factorize(a, a, s));
    const Eigen::VectorXd rhs = random_vector(a.size(), rng);
    const Eigen::VectorXd p = midpoint.solve_hessian(rhs);
    shells::EnergyEvaluation e1, e2;
    energy.evaluate(a, s, shells::part_hessian_22, e1);
    energy.evaluate(s, a, shells::part_hessian_11, e2);
    const Eigen::SparseMatrix<double> hessian =
        shells::symmetric_from_lower(e1.hessian_22) + shells::symmetric_from_lower(e2.hessian_11);
    const Eigen::VectorXd product = hessian * p;
    for (const int c : midpoint.free_coordinates())
      CHECK(product[c] == Approx(rhs[c]).margin(1e-8 * rhs.norm()));
  }
}

TEST_CASE("the rotation warm start follows a rigid rotation rigidly", "[geodesic]") {
  std::mt19937 rng(59);
  const test::TestMesh mesh = test::bumpy_grid(5, 4);
  const mesh::Topology topology = mesh.topology();
  const shells::DiscreteShellsEnergy energy(topology, {1.0, 1.0, 1e-2}, opencl::Runtime::instance(),
                                            false);
  const Eigen::VectorXd a = as_vector(mesh.positions);
  const Eigen::VectorXd b = as_vector(test::random_rigid_motion(mesh.positions, rng));
  const std::vector<Eigen::VectorXd> path =
      geodesic::rotation_interpolated_path(topology, a, b, 5, {});
  for (const Eigen::VectorXd& shell : path) CHECK(std::abs(energy.value(a, shell)) < 1e-18);
  // Linear interpolation shrinks the shell instead.
  CHECK(energy.value(a, geodesic::linear_path(a, b, 2)[0]) > 1e-3);
}
