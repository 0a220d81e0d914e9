// The nonlinear spline: the adjoint gradient against finite differences of F_K (natural,
// periodic, Hermite-style held frames, masked and moment-gauged shells, sigma > 0), the exact
// discrete cubic spline for the Euclidean energy (against an independent linear solve), held
// shells untouched, periodic splines closing smoothly, F_K below the piecewise geodesic's and
// the corners at interior keyframes removed; the exact Hessian against finite differences of
// the gradient; the three optimisers agree.

#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>

#include "fixtures.h"
#include "geodesic/discrete_geodesic.h"
#include "mesh/synthetic.h"
#include "shells/shell_energy.h"
#include "spline/piecewise_geodesic.h"
#include "spline/spline_energy.h"
#include "spline/spline_solver.h"

using namespace shellspline;

namespace {

using test::as_vector;
using test::random_vector;

spline::SplineFrames make_frames(std::size_t count, bool periodic,
                                 const std::vector<std::size_t>& held) {
  spline::SplineFrames frames;
  frames.count = count;
  frames.periodic = periodic;
  frames.held.assign(count, 0);
  for (const std::size_t k : held) frames.held[k] = 1;
  return frames;
}

/// Ellipsoid keyframes (half axes (2,1,1), (1,1,1), (1,2,1)) on a coarse octahedral sphere.
struct Ellipsoids {
  mesh::KeyframeSet set = mesh::ellipsoid_keyframes(2);
  mesh::Topology topology = mesh::build_topology(set.poses[0].size() / 3, set.faces, "ellipsoids");
  Eigen::VectorXd pose(std::size_t i) const { return as_vector(set.poses[i]); }
};

/// Frames with `keys` placed at `at` and every other frame the nearest keyframe.
std::vector<Eigen::VectorXd> frames_from_keys(std::size_t count,
                                              const std::vector<Eigen::VectorXd>& keys,
                                              const std::vector<std::size_t>& at) {
  std::vector<Eigen::VectorXd> shells(count);
  for (std::size_t k = 0; k < count; ++k) {
    std::size_t best = 0;
    for (std::size_t j = 1; j < at.size(); ++j)
      if (std::abs(double(at[j]) - double(k)) < std::abs(double(at[best]) - double(k))) best = j;
    shells[k] = keys[best];
  }
  return shells;
}

/// Compares the adjoint gradient with central differences of F_K (midpoints re-solved tightly
/// at every point); returns |g_fd - g| / |g|.
double gradient_error(spline::SplineEnergy& spline, const Eigen::VectorXd& x, double h) {
  Eigen::VectorXd gradient;
  spline.evaluate(x, &gradient);
  Eigen::VectorXd finite(x.size());
  Eigen::VectorXd probe = x;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    probe[i] = x[i] + h;
    const double plus = spline.evaluate(probe, nullptr);
    probe[i] = x[i] - h;
    const double minus = spline.evaluate(probe, nullptr);
    probe[i] = x[i];
    finite[i] = (plus - minus) / (2.0 * h);
  }
  spline.evaluate(x, nullptr);
  return (finite - gradient).norm() / gradient.norm();
}

spline::SplineEnergyOptions tight_midpoints() {
  spline::SplineEnergyOptions options;
  options.midpoint_tolerance = 1e-13;
  return options;
}

/// The velocity jump |(s_{k+1} - s_k) - (s_k - s_{k-1})| at every frame with two neighbours
/// (periodic: every frame; -1 elsewhere).
std::vector<double> velocity_jumps(const std::vector<Eigen::VectorXd>& shells, bool periodic) {
  const std::size_t count = shells.size();
  std::vector<double> jumps(count, -1.0);
  for (std::size_t k = 0; k < count; ++k) {
    if (!periodic && (k == 0 || k + 1 == count)) continue;
    const Eigen::VectorXd& before = shells[(k + count - 1) % count];
    const Eigen::VectorXd& after = shells[(k + 1) % count];
    jumps[k] = ((after - shells[k]) - (shells[k] - before)).norm();
  }
  return jumps;
}

/// The largest jump at an interior keyframe, and that jump over the median jump at the other
/// frames (how much the turning concentrates at the keyframes).
std::pair<double, double> keyframe_jump(const std::vector<double>& jumps,
                                        const std::vector<std::size_t>& keys) {
  double at_keys = 0.0;
  std::vector<double> others;
  for (std::size_t k = 0; k < jumps.size(); ++k) {
    if (jumps[k] < 0.0) continue;
    if (std::find(keys.begin(), keys.end(), k) != keys.end())
      at_keys = std::max(at_keys, jumps[k]);
    else
      others.push_back(jumps[k]);
  }
  std::nth_element(others.begin(), others.begin() + static_cast<long>(others.size() / 2),
                   others.end());
  return {at_keys, at_keys / others[others.size() / 2]};
}

/// The discrete natural (or periodic, or with extra held frames) cubic spline of the Euclidean
/// energy by one dense solve: minimise sum_k |x_{k-1} - 2 x_k + x_{k+1}|^2 over the free frames.
std::vector<Eigen::VectorXd> euclidean_spline(const spline::SplineFrames& frames,
                                              const std::vector<Eigen::VectorXd>& shells) {
  const auto count = static_cast<Eigen::Index>(frames.count);
  const Eigen::Index rows = frames.periodic ? count : count - 2;
  Eigen::MatrixXd second = Eigen::MatrixXd::Zero(rows, count);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const Eigen::Index k = frames.periodic ? r : r + 1;
    second(r, (k + count - 1) % count) += 1.0;
    second(r, k) -= 2.0;
    second(r, (k + 1) % count) += 1.0;
  }
  std::vector<Eigen::Index> free, held;
  for (Eigen::Index k = 0; k < count; ++k)
    (frames.held[static_cast<std::size_t>(k)] ? held : free).push_back(k);
  const Eigen::MatrixXd normal = second.transpose() * second;
  Eigen::MatrixXd a(free.size(), free.size()), b(free.size(), held.size());
  for (std::size_t i = 0; i < free.size(); ++i) {
    for (std::size_t j = 0; j < free.size(); ++j) a(i, j) = normal(free[i], free[j]);
    for (std::size_t j = 0; j < held.size(); ++j) b(i, j) = normal(free[i], held[j]);
  }
  const Eigen::Index n = shells[0].size();
  Eigen::MatrixXd given(held.size(), n);
  for (std::size_t j = 0; j < held.size(); ++j)
    given.row(static_cast<Eigen::Index>(j)) = shells[static_cast<std::size_t>(held[j])].transpose();
  const Eigen::MatrixXd solution = a.ldlt().solve(-b * given);
  std::vector<Eigen::VectorXd> out = shells;
  for (std::size_t i = 0; i < free.size(); ++i)
    out[static_cast<std::size_t>(free[i])] = solution.row(static_cast<Eigen::Index>(i)).transpose();
  return out;
}

}  // namespace

TEST_CASE("adjoint gradient of F_K matches finite differences (natural, moment gauge)",
          "[spline]") {
  std::mt19937 rng(61);
  const Ellipsoids e;
  const shells::DiscreteShellsEnergy energy(e.topology, {1.0, 1.0, 0.1},
                                            opencl::Runtime::instance(), false);
  const spline::SplineFrames frames = make_frames(7, false, {0, 3, 6});
  std::vector<Eigen::VectorXd> shells =
      frames_from_keys(7, {e.pose(0), e.pose(1), e.pose(2)}, {0, 3, 6});
  spline::piecewise_geodesic(energy, &e.topology, frames, shells, {});
  // Off the geodesic, so that every term and coupling contributes.
  for (std::size_t k : {1u, 2u, 4u, 5u}) shells[k] += 0.02 * random_vector(shells[k].size(), rng);
  spline::SplineEnergy spline(energy, frames, shells, {}, tight_midpoints());
  CHECK(gradient_error(spline, spline.free_values(), 1e-6) < 1e-5);
}

TEST_CASE("adjoint gradient of F_K + sigma E_K matches finite differences (periodic, masked)",
          "[spline]") {
  std::mt19937 rng(67);
  const test::TestMesh grid = test::bumpy_grid(3, 3);
  const mesh::Topology topology = grid.topology();
  const shells::DiscreteShellsEnergy energy(topology, {1.0, 1.0, 1e-2}, opencl::Runtime::instance(),
                                            false);
  const Eigen::VectorXd base = as_vector(grid.positions);
  const auto bent = [&](double factor) {
    Eigen::VectorXd shell = base;
    for (Eigen::Index v = 0; v < shell.size() / 3; ++v) {
      const double x = base[3 * v];
      shell[3 * v + 2] = factor * base[3 * v + 2] + 0.3 * (factor - 1.0) * x * x;
    }
    return shell;
  };
  const std::vector<std::uint32_t> fixed = {0, 1, 4};  // the corner's triangle: fixed in place
  const std::vector<Eigen::VectorXd> keys = {bent(1.0), bent(-0.5), bent(1.8)};
  for (const double sigma : {0.0, 0.5}) {
    const spline::SplineFrames frames = make_frames(6, true, {0, 2, 4});
    std::vector<Eigen::VectorXd> shells = frames_from_keys(6, keys, {0, 2, 4});
    spline::piecewise_geodesic(energy, &topology, frames, shells, fixed);
    for (std::size_t k : {1u, 3u, 5u}) {
      Eigen::VectorXd noise = 0.02 * random_vector(shells[k].size(), rng);
      for (const std::uint32_t v : fixed) noise.segment<3>(3 * v).setZero();
      shells[k] += noise;
    }
    spline::SplineEnergyOptions options = tight_midpoints();
    options.sigma = sigma;
    spline::SplineEnergy spline(energy, frames, shells, fixed, options);
    // The fixed vertices are not unknowns.
    CHECK(spline.unknowns() == 3 * (3 * 16 - 9));
    CHECK(gradient_error(spline, spline.free_values(), 1e-6) < 1e-5);
  }
}

TEST_CASE("adjoint gradient with held frames next to free ones (Hermite-style)", "[spline]") {
  std::mt19937 rng(71);
  const Ellipsoids e;
  const shells::DiscreteShellsEnergy energy(e.topology, {1.0, 1.0, 1e-2},
                                            opencl::Runtime::instance(), false);
  const spline::SplineFrames frames = make_frames(6, false, {0, 1, 4, 5});
  std::vector<Eigen::VectorXd> shells =
      frames_from_keys(6, {e.pose(0), e.pose(0), e.pose(2), e.pose(2)}, {0, 1, 4, 5});
  shells[1] = 0.9 * e.pose(0) + 0.1 * e.pose(1);
  shells[4] = 0.9 * e.pose(2) + 0.1 * e.pose(1);
  spline::piecewise_geodesic(energy, &e.topology, frames, shells, {});
  for (std::size_t k : {2u, 3u}) shells[k] += 0.02 * random_vector(shells[k].size(), rng);
  spline::SplineEnergy spline(energy, frames, shells, {}, tight_midpoints());
  CHECK(gradient_error(spline, spline.free_values(), 1e-6) < 1e-5);
}

TEST_CASE("with the Euclidean energy the spline is the discrete cubic spline", "[spline]") {
  std::mt19937 rng(73);
  const shells::EuclideanEnergy energy(12);
  struct Case {
    std::size_t count;
    bool periodic;
    std::vector<std::size_t> held;
  };
  for (const Case& c :
       {Case{9, false, {0, 3, 8}}, Case{10, true, {0, 4, 7}}, Case{11, false, {0, 1, 5, 9, 10}}}) {
    const spline::SplineFrames frames = make_frames(c.count, c.periodic, c.held);
    std::vector<Eigen::VectorXd> shells(c.count);
    for (Eigen::VectorXd& shell : shells) shell = random_vector(12, rng);
    const std::vector<Eigen::VectorXd> given = shells;
    const std::vector<Eigen::VectorXd> expected = euclidean_spline(frames, shells);
    for (const spline::Optimizer optimizer :
         {spline::Optimizer::newton, spline::Optimizer::lbfgs}) {
      std::vector<Eigen::VectorXd> result = given;
      spline::SplineOptions options;
      options.optimizer = optimizer;
      options.gradient.tolerance = 1e-10;
      options.gradient.max_iterations = 200000;
      options.first_radius = 0.0;
      const spline::SplineReport report =
          spline::minimize_spline(energy, frames, result, {}, options);
      REQUIRE(report.optimizer.converged);
      // The time-coupled preconditioner is the exact Hessian here: one Newton step, one product
      // (with the trust region not limiting the first step).
      if (optimizer == spline::Optimizer::newton) {
        CHECK(report.optimizer.iterations == 1);
        CHECK(report.hessian_products == 1);
      }
      double error = 0.0, scale = 0.0;
      for (std::size_t k = 0; k < c.count; ++k) {
        error = std::max(error, (result[k] - expected[k]).norm());
        scale = std::max(scale, expected[k].norm());
        if (frames.held[k]) CHECK((result[k].array() == given[k].array()).all());
      }
      CHECK(error < 1e-7 * scale);
    }
  }
}

TEST_CASE("spline through ellipsoids: below the piecewise geodesic, no corners, keys kept",
          "[spline]") {
  const Ellipsoids e;
  const shells::DiscreteShellsEnergy energy(e.topology, {1.0, 1.0, 0.1},
                                            opencl::Runtime::instance(), false);
  const std::vector<std::size_t> keys = {0, 4, 8};
  const spline::SplineFrames frames = make_frames(9, false, keys);
  std::vector<Eigen::VectorXd> geodesic =
      frames_from_keys(9, {e.pose(0), e.pose(1), e.pose(2)}, keys);
  const std::vector<Eigen::VectorXd> given = geodesic;
  spline::piecewise_geodesic(energy, &e.topology, frames, geodesic, {});
  std::vector<Eigen::VectorXd> result = geodesic;
  spline::SplineOptions options;
  options.gradient.tolerance = 1e-6;
  const spline::SplineReport report = spline::minimize_spline(energy, frames, result, {}, options);
  REQUIRE(report.optimizer.converged);
  CHECK(report.optimizer.iterations < 60);
  for (const std::size_t k : keys) CHECK((result[k].array() == given[k].array()).all());
  CHECK(report.spline_energy < 0.5 * report.initial_spline_energy);
  // The geodesic turns sharply at the middle keyframe and hardly elsewhere; the spline turns
  // much less there, about as much as elsewhere.
  const auto [geodesic_jump, geodesic_concentration] =
      keyframe_jump(velocity_jumps(geodesic, false), keys);
  const auto [spline_jump, spline_concentration] =
      keyframe_jump(velocity_jumps(result, false), keys);
  CHECK(spline_jump < 0.5 * geodesic_jump);
  CHECK(geodesic_concentration > 8.0);
  CHECK(spline_concentration < 2.5);
  // The spline energy's term at the keyframe (Figs. 11, 12) drops the most.
  spline::SplineEnergy on_geodesic(energy, frames, geodesic, {});
  on_geodesic.evaluate(on_geodesic.free_values(), nullptr);
  spline::SplineEnergy on_spline(energy, frames, result, {});
  on_spline.evaluate(on_spline.free_values(), nullptr);
  const std::size_t middle = 3;  // term index of frame 4
  REQUIRE(on_geodesic.term_frames()[middle] == 4);
  CHECK(on_spline.term_energies()[middle] < 0.25 * on_geodesic.term_energies()[middle]);
  CHECK(on_spline.spline_energy() == Approx(report.spline_energy).epsilon(1e-8));
}

TEST_CASE("periodic spline closes smoothly across the period", "[spline]") {
  const Ellipsoids e;
  const shells::DiscreteShellsEnergy energy(e.topology, {1.0, 1.0, 0.1},
                                            opencl::Runtime::instance(), false);
  const std::vector<std::size_t> keys = {0, 3, 6};
  const spline::SplineFrames frames = make_frames(9, true, keys);
  std::vector<Eigen::VectorXd> geodesic =
      frames_from_keys(9, {e.pose(0), e.pose(1), e.pose(2)}, keys);
  spline::piecewise_geodesic(energy, &e.topology, frames, geodesic, {});
  std::vector<Eigen::VectorXd> result = geodesic;
  const spline::SplineReport report = spline::minimize_spline(energy, frames, result, {});
  REQUIRE(report.optimizer.converged);
  CHECK(report.spline_energy < report.initial_spline_energy);
  // Frame 0 follows frame 8: the keyframe at the wrap loses its corner like the others.
  const std::vector<double> geodesic_jumps = velocity_jumps(geodesic, true);
  const std::vector<double> spline_jumps = velocity_jumps(result, true);
  CHECK(spline_jumps[0] < 0.75 * geodesic_jumps[0]);
  CHECK(keyframe_jump(geodesic_jumps, keys).second > 8.0);
  CHECK(keyframe_jump(spline_jumps, keys).second < 4.0);
  // and the spline's energy term there (Figs. 11, 12) drops the most.
  spline::SplineEnergy on_geodesic(energy, frames, geodesic, {});
  on_geodesic.evaluate(on_geodesic.free_values(), nullptr);
  spline::SplineEnergy on_spline(energy, frames, result, {});
  on_spline.evaluate(on_spline.free_values(), nullptr);
  REQUIRE(on_spline.term_frames()[0] == 0);
  CHECK(on_spline.term_energies()[0] < 0.5 * on_geodesic.term_energies()[0]);
}

TEST_CASE("gradient descent and L-BFGS reach the same shell spline", "[spline]") {
  const test::TestMesh a = test::folded_strip(2, 0.3);
  const mesh::Topology topology = a.topology();
  const shells::DiscreteShellsEnergy energy(topology, {1.0, 1.0, 1e-1}, opencl::Runtime::instance(),
                                            false);
  const std::vector<std::uint32_t> fixed = {0, 1, 2};
  const std::vector<Eigen::VectorXd> keys = {as_vector(a.positions),
                                             as_vector(test::folded_strip(2, 1.2).positions),
                                             as_vector(test::folded_strip(2, 0.6).positions)};
  const spline::SplineFrames frames = make_frames(5, false, {0, 2, 4});
  std::vector<Eigen::VectorXd> start = frames_from_keys(5, keys, {0, 2, 4});
  spline::piecewise_geodesic(energy, &topology, frames, start, fixed);
  spline::SplineOptions options;
  options.gradient.tolerance = 1e-6;
  options.gradient.max_iterations = 100000;
  std::vector<Eigen::VectorXd> by_lbfgs = start, by_descent = start;
  const spline::SplineReport fast =
      spline::minimize_spline(energy, frames, by_lbfgs, fixed, options);
  options.optimizer = spline::Optimizer::gradient_descent;
  const spline::SplineReport slow =
      spline::minimize_spline(energy, frames, by_descent, fixed, options);
  REQUIRE(fast.optimizer.converged);
  REQUIRE(slow.optimizer.converged);
  CHECK(fast.optimizer.iterations < slow.optimizer.iterations);
  CHECK(fast.spline_energy == Approx(slow.spline_energy).epsilon(1e-5));
  for (std::size_t k = 0; k < 5; ++k) CHECK((by_lbfgs[k] - by_descent[k]).norm() < 1e-3);
}

TEST_CASE("exact Hessian product matches finite differences of the gradient", "[spline]") {
  std::mt19937 rng(79);
  const Ellipsoids e;
  const shells::DiscreteShellsEnergy energy(e.topology, {1.0, 1.0, 0.1},
                                            opencl::Runtime::instance(), false);
  for (const bool periodic : {false, true}) {
    const spline::SplineFrames frames =
        periodic ? make_frames(6, true, {0, 3}) : make_frames(7, false, {0, 3, 6});
    std::vector<Eigen::VectorXd> shells =
        periodic ? frames_from_keys(6, {e.pose(0), e.pose(2)}, {0, 3})
                 : frames_from_keys(7, {e.pose(0), e.pose(1), e.pose(2)}, {0, 3, 6});
    spline::piecewise_geodesic(energy, &e.topology, frames, shells, {});
    for (std::size_t k = 0; k < shells.size(); ++k)
      if (!frames.held[k]) shells[k] += 0.02 * random_vector(shells[k].size(), rng);
    spline::SplineEnergyOptions options = tight_midpoints();
    options.sigma = periodic ? 0.3 : 0.0;
    spline::SplineEnergy spline(energy, frames, shells, {}, options);
    const Eigen::VectorXd x = spline.free_values();
    Eigen::VectorXd direction = random_vector(x.size(), rng);
    direction /= direction.norm();
    Eigen::VectorXd g0, plus, minus;
    spline.evaluate(x, &g0);
    spline.prepare_hessian();
    const Eigen::VectorXd product = spline.hessian_product(direction);
    // The product is symmetric: u . H v = v . H u.
    const Eigen::VectorXd other = random_vector(x.size(), rng);
    CHECK(other.dot(product) == Approx(direction.dot(spline.hessian_product(other))).epsilon(1e-6));
    const double h = 1e-5;
    spline.evaluate(x + h * direction, &plus);
    spline.evaluate(x - h * direction, &minus);
    const Eigen::VectorXd finite = (plus - minus) / (2.0 * h);
    CHECK((finite - product).norm() < 1e-4 * product.norm());
  }
}
