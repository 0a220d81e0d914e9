// How far a shell moves before a triangle turns over (mesh/triangle_flips.h), and damped
// Gauss-Newton stopping short of such a jump (solve/gauss_newton.h).

#include <catch2/catch.hpp>

#include <cmath>

#include "mesh/topology.h"
#include "mesh/triangle_flips.h"
#include "solve/gauss_newton.h"

using namespace shellspline;

namespace {

/// One triangle (0, 0, 0), (1, 0, 0), (0, 1, 0) whose third vertex moves by `motion`; the
/// others stay.
double single_triangle_fraction(double x, double y, double z) {
  const mesh::Topology topology = mesh::build_topology(3, {0, 1, 2}, "triangle");
  const std::vector<double> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::vector<double> displacement = {0, 0, 0, 0, 0, 0, x, y, z};
  return mesh::fraction_before_flip(topology, positions, displacement);
}

}  // namespace

TEST_CASE("a triangle turns over where its normal stands perpendicular to the first",
          "[triangle-flips]") {
  // The apex crosses the opposite side half way.
  CHECK(single_triangle_fraction(0.0, -2.0, 0.0) == Approx(0.5).epsilon(1e-14));
  // It stops short of the side, or moves within the plane: no flip.
  CHECK(single_triangle_fraction(0.0, -0.5, 0.0) == 1.0);
  CHECK(single_triangle_fraction(3.0, 2.0, 0.0) == 1.0);
  // Lifted while it sinks: n(t) = (0, -2t, 1 - 2t) stands perpendicular to (0, 0, 1) at 1/2.
  CHECK(single_triangle_fraction(0.0, -2.0, 2.0) == Approx(0.5).epsilon(1e-14));
  // Two vertices moving: n.z(t) = (1 - 2t)(1 + t) = 1 - t - 2t^2 has its positive root at 1/2.
  {
    const mesh::Topology topology = mesh::build_topology(3, {0, 1, 2}, "triangle");
    const std::vector<double> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const std::vector<double> displacement = {0, 0, 0, -2, 0, 0, 0, 1, 0};
    CHECK(mesh::fraction_before_flip(topology, positions, displacement) ==
          Approx(0.5).epsilon(1e-14));
  }
  // The least fraction over all triangles: the second one's n.z(t) = 1 - 8t.
  const mesh::Topology strip = mesh::build_topology(4, {0, 1, 2, 1, 3, 2}, "strip");
  const std::vector<double> positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  const std::vector<double> displacement = {0, 0, 0, 0, 0, 0, 0, 0, 0, -4, -4, 0};
  CHECK(mesh::fraction_before_flip(strip, positions, displacement) == Approx(0.125).epsilon(1e-14));
}

namespace {

/// r(x) = x - 3, plus 10 from x = 1 on: the jump of a triangle turning over, in one unknown.
class JumpingLine : public solve::LeastSquaresProblem {
 public:
  explicit JumpingLine(double jump_at) : jump_at_(jump_at) {}
  double energy(const Eigen::VectorXd& x) override {
    if (x[0] >= jump_at_) crossed = true;
    const double r = x[0] - 3.0 + (x[0] >= jump_at_ ? 10.0 : 0.0);
    return r * r;
  }
  double linearize(const Eigen::VectorXd& x, Eigen::VectorXd& gradient) override {
    at_ = x[0];
    gradient = Eigen::VectorXd::Constant(1, x[0] - 3.0 + (x[0] >= jump_at_ ? 10.0 : 0.0));
    return energy(x);
  }
  double curvature_scale() const override { return 1.0; }
  double solve_damped(double damping, const Eigen::VectorXd& rhs, Eigen::VectorXd& step) override {
    step = rhs / (1.0 + damping);
    return step.squaredNorm();
  }
  double fraction_before_jump(const Eigen::VectorXd& step) override {
    return at_ < jump_at_ && at_ + step[0] >= jump_at_ ? (jump_at_ - at_) / step[0] : 1.0;
  }
  bool crossed = false;

 private:
  double jump_at_;
  double at_ = 0.0;
};

}  // namespace

TEST_CASE("damped Gauss-Newton stops short of a jump of the residuals, not converged",
          "[triangle-flips]") {
  solve::GaussNewtonOptions options;
  options.step_tolerance = 1e-6;
  // The minimum x = 3 lies beyond the jump at 1: the iterates close in on the jump, half the
  // remaining way per step, never cross it, and the run ends stalled (by the step tolerance,
  // or once the steps gain less than stagnation_gain).
  JumpingLine blocked(1.0);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
  const solve::GaussNewtonReport report = solve::solve_gauss_newton(blocked, x, options);
  CHECK_FALSE(report.converged);
  CHECK(report.stalled);
  CHECK_FALSE(blocked.crossed);
  CHECK(x[0] < 1.0);
  CHECK(x[0] > 1.0 - 1e-4);
  CHECK(report.final_energy < report.initial_energy);
  // A jump beyond the minimum changes nothing: one full step, converged.
  JumpingLine beyond(5.0);
  x.setZero();
  const solve::GaussNewtonReport free_run = solve::solve_gauss_newton(beyond, x, options);
  CHECK(free_run.converged);
  CHECK(x[0] == Approx(3.0).margin(1e-9));
  CHECK_FALSE(beyond.crossed);
}
