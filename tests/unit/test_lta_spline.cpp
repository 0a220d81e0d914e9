// LΘA spline systems: the batched per-descriptor solve against an independent dense solve of
// the same energy, D^T D for a constant reference, periodic closing, Hermite and natural
// grids, linear and constant descriptors reproduced, the CPU and OpenCL paths agreeing.

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <random>

#include "cl/runtime.h"
#include "common/error.h"
#include "lta/spline_system.h"

using namespace shellspline;
using lta::BoundaryCondition;

namespace {

/// The spline energy of one descriptor, assembled densely from its definition:
/// sum_r w_r (z_r - a_r z_{r-1} - b_r z_{r+1})^2 with the weighted geodesic midpoint.
Eigen::MatrixXd dense_normal_matrix(const std::vector<double>& w, bool periodic) {
  const int n = static_cast<int>(w.size());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
  const int first = periodic ? 0 : 1;
  const int end = periodic ? n : n - 1;
  for (int r = first; r < end; ++r) {
    const int previous = (r - 1 + n) % n, next = (r + 1) % n;
    Eigen::VectorXd row = Eigen::VectorXd::Zero(n);
    const double sum = w[previous] + w[r];
    row[previous] -= w[previous] / sum;
    row[r] += 1.0;
    row[next] -= w[r] / sum;
    m += w[r] * row * row.transpose();
  }
  return m;
}

/// Minimises the dense energy over the free frames (keyframe values fixed).
std::vector<double> dense_spline(const std::vector<double>& w, const std::vector<double>& values,
                                 const std::vector<std::uint32_t>& is_key, bool periodic) {
  const Eigen::MatrixXd m = dense_normal_matrix(w, periodic);
  std::vector<int> free_frames, key_frames;
  for (int k = 0; k < static_cast<int>(w.size()); ++k)
    (is_key[k] ? key_frames : free_frames).push_back(k);
  std::vector<double> result = values;
  if (free_frames.empty()) return result;
  const int nf = static_cast<int>(free_frames.size());
  Eigen::MatrixXd a(nf, nf);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(nf);
  for (int i = 0; i < nf; ++i) {
    for (int j = 0; j < nf; ++j) a(i, j) = m(free_frames[i], free_frames[j]);
    for (const int k : key_frames) b[i] -= m(free_frames[i], k) * values[k];
  }
  const Eigen::VectorXd x = a.ldlt().solve(b);
  for (int i = 0; i < nf; ++i) result[free_frames[i]] = x[i];
  return result;
}

lta::SplineGrid grid_for(const std::vector<std::int64_t>& times, BoundaryCondition boundary,
                         std::optional<std::int64_t> period = std::nullopt) {
  return lta::make_spline_grid(times, boundary, period);
}

/// Random weights and keyframe values for `count` descriptors on `grid` (frame-major).
void random_problem(const lta::SplineGrid& grid, std::size_t count, std::mt19937& rng,
                    std::vector<double>& weights, std::vector<double>& values) {
  std::uniform_real_distribution<double> weight(0.2, 5.0), value(-2.0, 2.0);
  weights.resize(grid.frame_count * count);
  values.assign(grid.frame_count * count, 0.0);
  for (double& w : weights) w = weight(rng);
  for (const std::size_t k : grid.key_frames)
    for (std::size_t d = 0; d < count; ++d) values[k * count + d] = value(rng);
}

std::vector<double> column(const std::vector<double>& data, std::size_t count, std::size_t d) {
  std::vector<double> out(data.size() / count);
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = data[k * count + d];
  return out;
}

void check_against_dense(const lta::SplineGrid& grid, bool use_opencl) {
  std::mt19937 rng(7);
  const std::size_t count = 37;
  std::vector<double> weights, values;
  random_problem(grid, count, rng, weights, values);
  const std::vector<double> keys_only = values;
  lta::DescriptorSplineSolver solver(grid, opencl::Runtime::instance(), use_opencl);
  solver.solve(count, weights, values);
  for (std::size_t d = 0; d < count; ++d) {
    const std::vector<double> expected = dense_spline(
        column(weights, count, d), column(keys_only, count, d), grid.is_key, grid.periodic());
    for (std::size_t k = 0; k < grid.frame_count; ++k)
      CHECK(values[k * count + d] == Approx(expected[k]).margin(1e-10));
  }
}

}  // namespace

TEST_CASE("per-descriptor spline solve matches a dense solve of the energy", "[lta][spline]") {
  SECTION("natural, keyframes at arbitrary times") {
    check_against_dense(grid_for({-3, 4, 5, 17}, BoundaryCondition::natural), false);
  }
  SECTION("natural, two keyframes far apart") {
    check_against_dense(grid_for({0, 40}, BoundaryCondition::natural), false);
  }
  SECTION("hermite") {
    check_against_dense(grid_for({0, 1, 6, 11, 12}, BoundaryCondition::hermite), false);
  }
  SECTION("periodic, long and short periods, one or several keyframes") {
    check_against_dense(grid_for({3, 7, 20}, BoundaryCondition::periodic, 24), false);
    check_against_dense(grid_for({0}, BoundaryCondition::periodic, 9), false);
    check_against_dense(grid_for({22}, BoundaryCondition::periodic, 23), false);
    for (std::int64_t period = 1; period <= 6; ++period) {
      INFO("period " << period);
      check_against_dense(grid_for({0}, BoundaryCondition::periodic, period), false);
      if (period >= 3)
        check_against_dense(grid_for({0, 2}, BoundaryCondition::periodic, period), false);
    }
  }
}

TEST_CASE("the OpenCL spline kernel agrees with the CPU path", "[lta][spline][opencl]") {
  if (!opencl::Runtime::instance().uses_opencl()) {
    WARN("no OpenCL device: kernel path not tested");
    return;
  }
  check_against_dense(grid_for({0, 10, 20}, BoundaryCondition::natural), true);
  check_against_dense(grid_for({2, 9}, BoundaryCondition::periodic, 16), true);
  check_against_dense(grid_for({0, 1, 5, 6}, BoundaryCondition::hermite), true);
}

TEST_CASE("constant reference, natural conditions: the matrix is D^T D", "[lta][spline]") {
  // D: (K-1) x (K+1) second differences; rows 0 and 1 of D^T D are (1 -2 1) and (-2 5 -4 1).
  const int frames = 11;
  Eigen::MatrixXd second_differences = Eigen::MatrixXd::Zero(frames - 2, frames);
  for (int r = 0; r < frames - 2; ++r) second_differences.row(r).segment(r, 3) << 1, -2, 1;
  const Eigen::MatrixXd dtd = second_differences.transpose() * second_differences;
  CHECK(dtd.row(0).head(4) == (Eigen::RowVector4d() << 1, -2, 1, 0).finished());
  CHECK(dtd.row(1).head(5) == (Eigen::RowVectorXd(5) << -2, 5, -4, 1, 0).finished());
  CHECK(dtd.row(5).segment(3, 5) == (Eigen::RowVectorXd(5) << 1, -4, 6, -4, 1).finished());
  // The energy with unit weights is D^T D / 4 (the midpoint is the plain average).
  CHECK((dense_normal_matrix(std::vector<double>(frames, 1.0), false) - dtd / 4.0).norm() < 1e-14);

  // The interpolation matrix solves (D^T D)_ff z_f = -(D^T D)_fk z_k for every keyframe.
  const lta::SplineGrid grid = grid_for({0, 3, 10}, BoundaryCondition::natural);
  const std::vector<double> g = lta::constant_reference_interpolation(grid);
  const std::size_t keys = grid.key_frames.size();
  for (std::size_t j = 0; j < keys; ++j) {
    Eigen::VectorXd z(frames);
    for (int k = 0; k < frames; ++k) z[k] = g[static_cast<std::size_t>(k) * keys + j];
    const Eigen::VectorXd euler_lagrange = dtd * z;
    for (int k = 0; k < frames; ++k) {
      if (grid.is_key[static_cast<std::size_t>(k)])
        CHECK(z[k] == (grid.key_frames[j] == static_cast<std::size_t>(k) ? 1.0 : 0.0));
      else
        CHECK(std::abs(euler_lagrange[k]) < 1e-12);
    }
  }
}

TEST_CASE("periodic spline closes: fourth differences vanish across the wrap", "[lta][spline]") {
  const lta::SplineGrid grid = grid_for({1, 5, 8}, BoundaryCondition::periodic, 12);
  const std::vector<double> g = lta::constant_reference_interpolation(grid);
  const std::vector<double> key_values = {0.3, -1.2, 2.0};
  const int n = 12;
  std::vector<double> z(n, 0.0);
  for (int k = 0; k < n; ++k)
    for (std::size_t j = 0; j < 3; ++j)
      z[k] += g[static_cast<std::size_t>(k) * 3 + j] * key_values[j];
  for (int k = 0; k < n; ++k) {
    if (grid.is_key[static_cast<std::size_t>(k)]) continue;
    const auto at = [&](int i) { return z[static_cast<std::size_t>((i % n + n) % n)]; };
    const double fourth = at(k - 2) - 4 * at(k - 1) + 6 * at(k) - 4 * at(k + 1) + at(k + 2);
    INFO("frame " << k);
    CHECK(std::abs(fourth) < 1e-12);
  }
}

TEST_CASE("linear descriptors stay linear, repeated keyframes stay constant", "[lta][spline]") {
  SECTION("constant reference: linear in time, natural and hermite") {
    for (const BoundaryCondition boundary :
         {BoundaryCondition::natural, BoundaryCondition::hermite}) {
      const lta::SplineGrid grid = grid_for({0, 1, 7, 19, 20}, boundary);
      const std::vector<double> g = lta::constant_reference_interpolation(grid);
      for (std::size_t k = 0; k < grid.frame_count; ++k) {
        double z = 0.0;
        for (std::size_t j = 0; j < 5; ++j)
          z += g[k * 5 + j] * (0.5 + 0.25 * static_cast<double>(grid.key_frames[j]));
        CHECK(z == Approx(0.5 + 0.25 * static_cast<double>(k)).margin(1e-12));
      }
    }
  }
  SECTION("any reference weights: a repeated value everywhere") {
    std::mt19937 rng(3);
    for (const bool periodic : {false, true}) {
      const lta::SplineGrid grid = periodic ? grid_for({2, 9}, BoundaryCondition::periodic, 15)
                                            : grid_for({0, 6, 14}, BoundaryCondition::natural);
      const std::size_t count = 5;
      std::vector<double> weights, values;
      random_problem(grid, count, rng, weights, values);
      for (const std::size_t k : grid.key_frames)
        for (std::size_t d = 0; d < count; ++d)
          values[k * count + d] = 1.5 + static_cast<double>(d);
      lta::DescriptorSplineSolver solver(grid, opencl::Runtime::instance(), false);
      solver.solve(count, weights, values);
      for (std::size_t k = 0; k < grid.frame_count; ++k)
        for (std::size_t d = 0; d < count; ++d)
          CHECK(values[k * count + d] == Approx(1.5 + static_cast<double>(d)).epsilon(1e-13));
    }
  }
}

TEST_CASE("spline grids: times, periods and Hermite keyframes are checked", "[lta][spline]") {
  const lta::SplineGrid natural = grid_for({-5, 0, 12}, BoundaryCondition::natural);
  CHECK(natural.first_time == -5);
  CHECK(natural.frame_count == 18);
  CHECK(natural.key_frames == std::vector<std::size_t>{0, 5, 17});
  const lta::SplineGrid periodic = grid_for({3, 9}, BoundaryCondition::periodic, 12);
  CHECK(periodic.first_time == 0);
  CHECK(periodic.frame_count == 12);
  CHECK_THROWS_AS(grid_for({}, BoundaryCondition::natural), Error);
  CHECK_THROWS_AS(grid_for({0, 5, 5}, BoundaryCondition::natural), Error);
  CHECK_THROWS_AS(grid_for({5, 0}, BoundaryCondition::natural), Error);
  CHECK_THROWS_AS(grid_for({0, 12}, BoundaryCondition::periodic, 12), Error);
  CHECK_THROWS_AS(grid_for({-1, 3}, BoundaryCondition::periodic, 12), Error);
  CHECK_THROWS_AS(grid_for({0, 3}, BoundaryCondition::periodic), Error);
  CHECK_THROWS_AS(grid_for({0, 1, 10}, BoundaryCondition::hermite), Error);
  CHECK_THROWS_AS(grid_for({0, 9, 10}, BoundaryCondition::hermite), Error);
  CHECK_NOTHROW(grid_for({0, 1, 9, 10}, BoundaryCondition::hermite));
  CHECK_NOTHROW(grid_for({4, 5}, BoundaryCondition::hermite));
}
