// Prolongation by detail transfer (lib/multires): keyframes come back bit for bit, rigid motions
// carry over, frames do not depend on each other or on the thread count, the fixed systems and
// the blending weights have their defining properties, and degenerations are found and repaired.

#include <omp.h>
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "cl/element_shim.h"
#include "common/error.h"
#include "common/parallel.h"
#include "fixtures.h"
#include "mesh/synthetic.h"
#include "multires/constrained_system.h"
#include "multires/decimate.h"
#include "multires/degeneration.h"
#include "multires/keyframe_blend.h"
#include "multires/prolongate.h"

using namespace shellspline;

namespace {

/// The bending tube of `fstack generate bar`, smaller, decimated simultaneously.
struct Hierarchy {
  mesh::KeyframeSet keys;
  mesh::Topology fine;
  multires::Decimation coarse;
};

Hierarchy bar_hierarchy(bool with_fixed) {
  Hierarchy h;
  h.keys = mesh::bar_keyframes(12, 21, 1.2);
  if (!with_fixed) h.keys.fixed.clear();
  h.fine = mesh::build_topology(h.keys.poses[0].size() / 3, h.keys.faces, "bar");
  multires::DecimationOptions options;
  options.target_vertices = 60;
  h.coarse =
      multires::decimate(h.fine, h.keys.poses, h.keys.fixed, options, opencl::Runtime::instance());
  return h;
}

multires::Prolongation prolongation_of(const Hierarchy& h,
                                       multires::ProlongationOptions options = {}) {
  return multires::Prolongation(h.fine, h.keys.fixed, h.keys.times, h.keys.poses, h.coarse.kept,
                                std::nullopt, options);
}

/// The coarse keyframes blended linearly: a crude coarse path with frames between the keys.
std::vector<double> coarse_between(const Hierarchy& h, std::int64_t time) {
  const std::size_t j = time < 10 ? 0 : 1;
  const double s = double(time - h.keys.times[j]) / 10.0;
  const std::vector<double> a = multires::restrict_positions(h.keys.poses[j], h.coarse.kept);
  const std::vector<double> b = multires::restrict_positions(h.keys.poses[j + 1], h.coarse.kept);
  std::vector<double> x(a.size());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = (1 - s) * a[i] + s * b[i];
  return x;
}

double largest_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double largest = 0;
  for (std::size_t i = 0; i < a.size(); ++i) largest = std::max(largest, std::abs(a[i] - b[i]));
  return largest;
}

}  // namespace

TEST_CASE("prolongate(decimate(keys)) gives back every keyframe bit for bit", "[prolongate]") {
  for (const bool with_fixed : {true, false}) {
    const Hierarchy h = bar_hierarchy(with_fixed);
    if (with_fixed) REQUIRE(h.coarse.fixed.size() < h.keys.fixed.size());  // some fixed removed
    multires::ProlongationOptions options;
    options.blend = with_fixed ? multires::BlendKind::spline : multires::BlendKind::linear;
    const multires::Prolongation prolongation = prolongation_of(h, options);
    for (std::size_t j = 0; j < h.keys.poses.size(); ++j) {
      std::vector<double> fine;
      const multires::ProlongationReport report = prolongation.prolongate(
          h.keys.times[j], multires::restrict_positions(h.keys.poses[j], h.coarse.kept), fine);
      CHECK(fine == h.keys.poses[j]);
      CHECK(report.degenerate == 0);
    }
  }
}

TEST_CASE("a rigidly moved coarse keyframe prolongates to the rigidly moved fine keyframe",
          "[prolongate]") {
  const Hierarchy h = bar_hierarchy(false);
  const multires::Prolongation prolongation = prolongation_of(h);
  std::mt19937 rng(4);
  for (std::size_t j = 0; j < h.keys.poses.size(); ++j) {
    // One random rigid motion of the fine keyframe, restricted to the coarse vertices.
    const std::vector<double> moved_fine = test::random_rigid_motion(h.keys.poses[j], rng);
    const std::vector<double> moved_coarse =
        multires::restrict_positions(moved_fine, h.coarse.kept);
    std::vector<double> fine;
    prolongation.prolongate(h.keys.times[j], moved_coarse, fine);
    CHECK(largest_difference(fine, moved_fine) < 1e-10);
  }
}

TEST_CASE("prolongated frames are independent of each other and of the thread count",
          "[prolongate]") {
  const Hierarchy h = bar_hierarchy(true);
  const multires::Prolongation prolongation = prolongation_of(h);
  const std::size_t frame_count = 21;
  std::vector<std::vector<double>> serial(frame_count), parallel(frame_count), alone(1);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  for (std::size_t t = 0; t < frame_count; ++t)
    prolongation.prolongate(std::int64_t(t), coarse_between(h, std::int64_t(t)), serial[t]);
  omp_set_num_threads(2);
  parallel_for_dynamic(frame_count, [&](std::size_t t) {
    prolongation.prolongate(std::int64_t(t), coarse_between(h, std::int64_t(t)), parallel[t]);
  });
  omp_set_num_threads(threads);
  for (std::size_t t = 0; t < frame_count; ++t) CHECK(serial[t] == parallel[t]);
  // A second setup that only ever sees frame 7 gives the same frame.
  const multires::Prolongation other = prolongation_of(h);
  other.prolongate(7, coarse_between(h, 7), alone[0]);
  CHECK(alone[0] == serial[7]);
  // Kept vertices take the coarse positions; frames in between differ from the keyframes.
  const std::vector<double> coarse = coarse_between(h, 5);
  for (std::size_t c = 0; c < h.coarse.kept.size(); ++c)
    for (int a = 0; a < 3; ++a) CHECK(serial[5][3 * h.coarse.kept[c] + a] == coarse[3 * c + a]);
  CHECK(largest_difference(serial[5], h.keys.poses[0]) > 0.01);
  // Fixed vertices that the decimation removed stay where the nearest keyframe holds them.
  for (const std::uint32_t v : h.keys.fixed)
    if (!std::binary_search(h.coarse.kept.begin(), h.coarse.kept.end(), v))
      for (int a = 0; a < 3; ++a) CHECK(serial[13][3 * v + a] == h.keys.poses[1][3 * v + a]);
}

TEST_CASE("blending weights: a partition of unity, exact at keyframes, smooth between",
          "[prolongate][blend]") {
  const std::vector<std::int64_t> times = {0, 1000, 3000, 4000};
  const multires::KeyframeBlend spline(times, multires::BlendKind::spline, std::nullopt);
  const multires::KeyframeBlend linear(times, multires::BlendKind::linear, std::nullopt);
  for (std::size_t j = 0; j < times.size(); ++j) {
    std::vector<double> unit(times.size(), 0.0);
    unit[j] = 1.0;
    CHECK(spline.weights(times[j]) == unit);
    CHECK(linear.weights(times[j]) == unit);
  }
  const std::vector<double> y = {0.3, -1.2, 0.7, 2.0};
  const auto value = [&](const multires::KeyframeBlend& blend, std::int64_t t) {
    const std::vector<double> w = blend.weights(t);
    double sum = 0, weight_sum = 0, time = 0;
    for (std::size_t j = 0; j < w.size(); ++j) {
      sum += w[j] * y[j];
      weight_sum += w[j];
      time += w[j] * double(times[j]);
    }
    CHECK(weight_sum == Approx(1.0).epsilon(1e-14));
    CHECK(time == Approx(double(t)).epsilon(1e-12));  // linear functions are reproduced
    return sum;
  };
  for (std::int64_t t = 0; t <= 4000; t += 50) value(spline, t);
  // C1 at the inner keyframes: one-sided slopes agree for the spline, not for the linear blend.
  for (const std::int64_t knot : {std::int64_t(1000), std::int64_t(3000)}) {
    const double left = value(spline, knot) - value(spline, knot - 1);
    const double right = value(spline, knot + 1) - value(spline, knot);
    CHECK(left == Approx(right).epsilon(1e-2));
    const double linear_left = value(linear, knot) - value(linear, knot - 1);
    const double linear_right = value(linear, knot + 1) - value(linear, knot);
    CHECK(std::abs(linear_left - linear_right) > 1e-4);
  }
  // Before the first and after the last keyframe: the end keyframes.
  CHECK(spline.weights(-5) == spline.weights(0));
  CHECK(spline.weights(4100) == spline.weights(4000));
  // Periodic: one period later is the same, and the last keyframe blends into the first.
  const multires::KeyframeBlend periodic({0, 4, 8}, multires::BlendKind::spline, 12);
  CHECK(periodic.weights(14) == periodic.weights(2));
  const std::vector<double> w = periodic.weights(10);
  CHECK(w[0] == Approx(w[2]).epsilon(1e-12));
  CHECK(w[0] + w[1] + w[2] == Approx(1.0).epsilon(1e-14));
  // One keyframe: always its own; two periodic keyframes: symmetric between them.
  CHECK(multires::KeyframeBlend({3}, multires::BlendKind::spline, 10).weights(8) ==
        std::vector<double>{1.0});
  const multires::KeyframeBlend two({0, 5}, multires::BlendKind::spline, 10);
  CHECK(two.weights(2)[1] == Approx(two.weights(7)[0]).epsilon(1e-12));
  CHECK_THROWS_AS(multires::KeyframeBlend({0, 12}, multires::BlendKind::spline, 12), Error);
}

TEST_CASE("the fixed systems: constants, affine targets and minimality", "[prolongate][systems]") {
  test::TestMesh grid = test::bumpy_grid(8, 8);
  for (std::size_t v = 0; v < grid.positions.size() / 3; ++v) grid.positions[3 * v + 2] = 0;
  const mesh::Topology topology = grid.topology();
  const multires::CotangentLaplacian laplacian =
      multires::cotangent_laplacian(topology, {grid.positions});
  const std::vector<std::uint32_t> held = {0, 8, 40, 44, 72, 80};
  const multires::ConstrainedSystem poisson(topology, laplacian.stiffness, held);

  // Poisson with the sides of an affine image as targets reproduces the affine image.
  const double map[3][3] = {{1.2, 0.3, 0.0}, {-0.4, 0.9, 0.0}, {0.5, 0.1, 1.0}};
  std::vector<double> image(grid.positions.size());
  for (std::size_t v = 0; v < grid.positions.size() / 3; ++v)
    for (int r = 0; r < 3; ++r)
      image[3 * v + r] =
          map[r][0] * grid.positions[3 * v] + map[r][1] * grid.positions[3 * v + 1] + 0.25 * r;
  std::vector<double> load(image.size(), 0.0);
  for (std::size_t f = 0; f < topology.face_count(); ++f)
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t a = topology.faces[3 * f + (c + 1) % 3],
                          b = topology.faces[3 * f + (c + 2) % 3];
      const double w = laplacian.corner_weights[3 * f + c];
      for (int r = 0; r < 3; ++r) {
        load[3 * b + r] += w * (image[3 * b + r] - image[3 * a + r]);
        load[3 * a + r] -= w * (image[3 * b + r] - image[3 * a + r]);
      }
    }
  std::vector<double> values;
  for (const std::uint32_t v : held) values.insert(values.end(), &image[3 * v], &image[3 * v + 3]);
  std::vector<double> x;
  poisson.solve(values, load, x);
  CHECK(largest_difference(x, image) < 1e-12);

  // Without a load, equal constrained positions give a constant; otherwise a minimiser of
  // x^T K x: a random perturbation of the free vertices never lowers it.
  std::vector<double> same(values.size());
  for (std::size_t i = 0; i < same.size(); ++i) same[i] = 0.5 - double(i % 3);
  poisson.solve(same, {}, x);
  for (std::size_t v = 0; v < x.size() / 3; ++v)
    for (int r = 0; r < 3; ++r) CHECK(x[3 * v + r] == Approx(0.5 - r).margin(1e-12));
  poisson.solve(values, {}, x);
  const auto energy = [&](const std::vector<double>& y) {
    double e = 0;
    for (int r = 0; r < 3; ++r) {
      Eigen::VectorXd coordinate(Eigen::Index(y.size() / 3));
      for (std::size_t v = 0; v < y.size() / 3; ++v) coordinate[Eigen::Index(v)] = y[3 * v + r];
      e += coordinate.dot(laplacian.stiffness * coordinate);
    }
    return e;
  };
  std::mt19937 rng(9);
  std::vector<double> perturbed = test::perturbed(x, 1e-3, rng);
  for (const std::uint32_t v : held)
    for (int r = 0; r < 3; ++r) perturbed[3 * v + r] = x[3 * v + r];
  CHECK(energy(perturbed) > energy(x));
}

TEST_CASE("a flipped patch is found and repaired locally", "[prolongate][repair]") {
  const test::TestMesh grid = test::bumpy_grid(12, 12);
  const mesh::Topology topology = grid.topology();
  const multires::KeyframeShapes shapes(topology, {grid.positions});
  multires::ShellShape expected;
  shapes.blend({1.0}, expected);
  const multires::DegenerationOptions options;
  REQUIRE(
      multires::find_degenerate_faces(topology, grid.positions, expected, shapes, options).empty());

  // Push the centre vertex across its neighbours: its fan folds over.
  std::vector<double> x = grid.positions;
  const std::uint32_t centre = 6 * 13 + 6;
  x[3 * centre] += 2.5 / 12.0;
  x[3 * centre + 2] -= 0.05;
  const std::vector<std::uint32_t> degenerate =
      multires::find_degenerate_faces(topology, x, expected, shapes, options);
  REQUIRE(!degenerate.empty());

  std::vector<char> movable(topology.vertex_count, 1);
  for (std::size_t e = 0; e < topology.edge_count(); ++e)
    if (topology.is_boundary_edge(e))
      movable[topology.edge_vertices[2 * e]] = movable[topology.edge_vertices[2 * e + 1]] = 0;
  const std::vector<double> before = x;
  const multires::RepairCount count = multires::repair_degenerate_faces(
      topology, multires::vertex_face_adjacency(topology), x, grid.positions, movable, movable,
      expected, shapes.keyframe(0), shapes, options);
  CHECK(count.found == degenerate.size());
  CHECK(count.remaining == 0);
  CHECK(multires::find_degenerate_faces(topology, x, expected, shapes, options).empty());
  // Only the region around the fold moved, and the shape came back close to the keyframe.
  for (std::size_t v = 0; v < topology.vertex_count; ++v) {
    const double dx = double(v % 13) - 6, dy = double(v / 13) - 6;
    if (std::max(std::abs(dx), std::abs(dy)) > 4)
      for (int a = 0; a < 3; ++a) CHECK(x[3 * v + a] == before[3 * v + a]);
  }
  CHECK(largest_difference(x, grid.positions) < 0.25 / 12.0);
}

TEST_CASE("prolongation repairs the folds a bad coarse shell causes", "[prolongate][repair]") {
  const Hierarchy h = bar_hierarchy(false);
  multires::ProlongationOptions no_repair;
  no_repair.repair = false;
  const multires::Prolongation counting = prolongation_of(h, no_repair);
  const multires::Prolongation repairing = prolongation_of(h);
  // The straight keyframe with one coarse vertex shifted along the tube, which squeezes the
  // fine triangles around it: a little (repaired with the coarse vertices held), and so far that
  // it lands on the next coarse vertex (the coarse shell is folded there: the repair has to
  // move coarse vertices too).
  for (const double shift : {0.08, 0.3}) {
    std::vector<double> coarse = multires::restrict_positions(h.keys.poses[1], h.coarse.kept);
    coarse[3 * (h.coarse.kept.size() / 2) + 2] += shift;
    std::vector<double> counted, repaired;
    const multires::ProlongationReport before = counting.prolongate(10, coarse, counted);
    const multires::ProlongationReport after = repairing.prolongate(10, coarse, repaired);
    REQUIRE(before.degenerate > 0);
    CHECK(before.remaining == before.degenerate);
    CHECK(after.degenerate == before.degenerate);
    CHECK(after.remaining == 0);
    bool coarse_held = true;
    for (std::size_t c = 0; c < h.coarse.kept.size(); ++c)
      for (int a = 0; a < 3; ++a)
        coarse_held &= repaired[3 * h.coarse.kept[c] + a] == coarse[3 * c + a];
    CHECK(coarse_held == (shift < 0.1));
  }
}
