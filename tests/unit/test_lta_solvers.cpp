// Generic numerics under the LΘA reconstruction: shared Cholesky factors (block ordering,
// concurrent solves, the single-precision copy), preconditioned CG and damped Gauss-Newton,
// each against an independent dense computation.

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <random>
#include <thread>

#include "common/idle_cores.h"
#include "solve/gauss_newton.h"
#include "solve/pcg.h"
#include "solve/shared_cholesky.h"

using namespace shellspline;

namespace {

/// A sparse SPD matrix with 3x3 blocks on the graph of a periodic grid (lower triangle), and
/// its dense twin.
struct BlockMatrix {
  Eigen::SparseMatrix<double> lower;
  Eigen::MatrixXd dense;
};

BlockMatrix grid_block_matrix(int side, std::mt19937& rng) {
  const int groups = side * side;
  const int n = 3 * groups;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
  for (int g = 0; g < groups; ++g) {
    const int x = g % side, y = g / side;
    for (const int h : {((x + 1) % side) + y * side, x + ((y + 1) % side) * side}) {
      Eigen::Matrix<double, 6, 3> edge;  // a random element coupling g and h
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < 3; ++c) edge(r, c) = u(rng);
      Eigen::Matrix<double, 6, 6> stiffness = edge * edge.transpose();
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
          dense.block(3 * (a ? h : g), 3 * (b ? h : g), 3, 3) +=
              stiffness.block(3 * a, 3 * b, 3, 3);
    }
  }
  dense += 0.1 * Eigen::MatrixXd::Identity(n, n);
  BlockMatrix out;
  out.dense = dense;
  out.lower = dense.triangularView<Eigen::Lower>().toDenseMatrix().sparseView();
  out.lower.makeCompressed();
  return out;
}

}  // namespace

TEST_CASE("shared Cholesky: block ordering, concurrent solves, single-precision copy", "[solve]") {
  std::mt19937 rng(17);
  const BlockMatrix m = grid_block_matrix(9, rng);
  Eigen::VectorXd b(m.dense.rows());
  for (Eigen::Index i = 0; i < b.size(); ++i) b[i] = std::sin(0.37 * static_cast<double>(i));
  const double shift = 0.5;
  const Eigen::MatrixXd shifted = m.dense + shift * Eigen::MatrixXd::Identity(b.size(), b.size());
  const Eigen::VectorXd expected = shifted.ldlt().solve(b);
  solve::CholmodWorkspace workspace;
  for (const int block_size : {1, 3}) {
    INFO("block size " << block_size);
    const solve::CholeskyAnalysis analysis(m.lower, block_size, workspace);
    solve::CholeskyFactor factor(analysis, workspace);
    REQUIRE(factor.factorize(m.lower, shift, workspace));
    Eigen::VectorXd x;
    factor.solve(b, x, workspace);
    CHECK((x - expected).norm() < 1e-10 * expected.norm());

    // Two threads solving with one factor at once get the serial answer, bit for bit.
    Eigen::VectorXd x1, x2;
    std::thread other([&] {
      solve::CholmodWorkspace own;
      for (int repeat = 0; repeat < 20; ++repeat) factor.solve(b, x1, own);
    });
    solve::CholmodWorkspace mine;
    for (int repeat = 0; repeat < 20; ++repeat) factor.solve(b, x2, mine);
    other.join();
    CHECK(x1 == x);
    CHECK(x2 == x);

    const solve::SinglePrecisionFactor rounded(factor);
    std::vector<double> scratch;
    Eigen::VectorXd y;
    rounded.solve(b, y, scratch);
    CHECK((y - expected).norm() < 1e-5 * expected.norm());
    CHECK(rounded.bytes() < factor.bytes());
  }
  // An indefinite matrix is reported, not factorized.
  solve::CholeskyFactor factor(solve::CholeskyAnalysis(m.lower, 3, workspace), workspace);
  CHECK_FALSE(factor.factorize(m.lower, -1e3, workspace));
}

TEST_CASE("single-precision solves: supernodes of every width modulo the column blocks",
          "[solve]") {
  // A dense matrix is one supernode of all its columns, a block tridiagonal one a chain of
  // supernodes with rows below them: between them the solves' four-column blocks meet every
  // remainder of 0 to 3 columns, with and without rows below.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  solve::CholmodWorkspace workspace;
  for (const int n : {3, 4, 5, 6, 7, 8, 9, 10, 11, 37}) {
    for (const bool dense : {true, false}) {
      INFO("n " << n << (dense ? " dense" : " block tridiagonal"));
      const int size = dense ? n : 8 * n;
      Eigen::MatrixXd a = Eigen::MatrixXd::Zero(size, size);
      for (int i = 0; i < size; ++i)
        for (int j = 0; j <= i; ++j)
          if (dense || i / n - j / n <= 1) a(i, j) = a(j, i) = u(rng);
      a += 2.0 * n * Eigen::MatrixXd::Identity(size, size);
      Eigen::SparseMatrix<double> lower =
          a.triangularView<Eigen::Lower>().toDenseMatrix().sparseView();
      lower.makeCompressed();
      const solve::CholeskyAnalysis analysis(lower, 1, workspace);
      solve::CholeskyFactor factor(analysis, workspace);
      REQUIRE(factor.factorize(lower, 0.0, workspace));
      Eigen::VectorXd b(size);
      for (int i = 0; i < size; ++i) b[i] = std::cos(0.3 * i);
      const Eigen::VectorXd expected = a.ldlt().solve(b);
      const solve::SinglePrecisionFactor rounded(factor);
      std::vector<double> scratch;
      Eigen::VectorXd x;
      rounded.solve(b, x, scratch);
      CHECK((x - expected).norm() < 1e-5 * expected.norm());
      // Rounded in the factor's own memory: the same floats, so the same solves bit for bit.
      auto consumed = std::make_unique<solve::CholeskyFactor>(analysis, workspace);
      REQUIRE(consumed->factorize(lower, 0.0, workspace));
      const solve::SinglePrecisionFactor in_place(std::move(consumed));
      Eigen::VectorXd x_in_place;
      in_place.solve(b, x_in_place, scratch);
      CHECK(x_in_place == x);
      CHECK(in_place.bytes() == rounded.bytes());
    }
  }
}

TEST_CASE("single-precision solves split over two cores give one result", "[solve]") {
  // A grid's factor splits into two subtrees of about equal size under a top separator; the
  // solve gets the same bits whether an idle core runs the second subtree or not, and agrees
  // with the unsplit solve to rounding.
  std::mt19937 rng(29);
  const BlockMatrix m = grid_block_matrix(24, rng);
  Eigen::VectorXd b(m.dense.rows());
  for (Eigen::Index i = 0; i < b.size(); ++i) b[i] = std::cos(0.11 * static_cast<double>(i));
  const Eigen::VectorXd expected = m.dense.ldlt().solve(b);
  solve::CholmodWorkspace workspace;
  const solve::CholeskyAnalysis analysis(m.lower, 3, workspace);
  solve::CholeskyFactor factor(analysis, workspace);
  REQUIRE(factor.factorize(m.lower, 0.0, workspace));
  const solve::SinglePrecisionFactor whole(factor);
  const solve::SinglePrecisionFactor split(factor, 0);
  REQUIRE_FALSE(whole.is_split());
  REQUIRE(split.is_split());
  std::vector<double> scratch;
  Eigen::VectorXd x_whole, x_alone, x_helped;
  whole.solve(b, x_whole, scratch);
  split.solve(b, x_alone, scratch);
  {
    const ScopedIdleCores lent(1);
    for (int repeat = 0; repeat < 5; ++repeat) {
      split.solve(b, x_helped, scratch);
      CHECK(x_helped == x_alone);
    }
  }
  CHECK((x_alone - expected).norm() < 1e-5 * expected.norm());
  CHECK((x_alone - x_whole).norm() < 1e-12 * x_whole.norm());
}

TEST_CASE("preconditioned CG solves SPD systems to its tolerance", "[solve]") {
  std::mt19937 rng(23);
  const BlockMatrix m = grid_block_matrix(7, rng);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(m.dense.rows(), -1.0, 2.0);
  const Eigen::VectorXd expected = m.dense.ldlt().solve(b);
  const solve::LinearOperator apply = [&](const Eigen::VectorXd& v, Eigen::VectorXd& y) {
    y = m.dense * v;
  };
  const Eigen::VectorXd inverse_diagonal = m.dense.diagonal().cwiseInverse();
  const solve::LinearOperator jacobi = [&](const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    z = inverse_diagonal.cwiseProduct(r);
  };
  for (const solve::PcgStop stop :
       {solve::PcgStop::residual, solve::PcgStop::preconditioned_residual}) {
    solve::PcgOptions options;
    options.relative_tolerance = 1e-10;
    options.max_iterations = 1000;
    options.stop = stop;
    Eigen::VectorXd x;
    const solve::PcgResult result = solve::preconditioned_cg(apply, jacobi, b, x, options);
    CHECK(result.converged);
    CHECK((x - expected).norm() < 1e-7 * expected.norm());
  }
  // The exact inverse as preconditioner: one iteration.
  const Eigen::LDLT<Eigen::MatrixXd> exact(m.dense);
  const solve::LinearOperator perfect = [&](const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    z = exact.solve(r);
  };
  Eigen::VectorXd x;
  solve::PcgOptions options;
  options.stop = solve::PcgStop::preconditioned_residual;
  const solve::PcgResult result = solve::preconditioned_cg(apply, perfect, b, x, options);
  CHECK(result.iterations == 1);
  CHECK((x - expected).norm() < 1e-10 * expected.norm());
}

namespace {

/// Rosenbrock's function as least squares, r = (10 (y - x^2), 1 - x): a curved valley that
/// undamped Gauss-Newton steps overshoot from far away.
class RosenbrockResiduals : public solve::LeastSquaresProblem {
 public:
  double energy(const Eigen::VectorXd& p) override { return residual(p).squaredNorm(); }
  double linearize(const Eigen::VectorXd& p, Eigen::VectorXd& gradient) override {
    jacobian_ << -20.0 * p[0], 10.0, -1.0, 0.0;
    gradient = jacobian_.transpose() * residual(p);
    return energy(p);
  }
  double curvature_scale() const override {
    return (jacobian_.transpose() * jacobian_).diagonal().mean();
  }
  double solve_damped(double damping, const Eigen::VectorXd& rhs, Eigen::VectorXd& step) override {
    step = (jacobian_.transpose() * jacobian_ + damping * Eigen::Matrix2d::Identity())
               .ldlt()
               .solve(rhs);
    return (jacobian_ * step).squaredNorm();
  }

 private:
  static Eigen::Vector2d residual(const Eigen::VectorXd& p) {
    return {10.0 * (p[1] - p[0] * p[0]), 1.0 - p[0]};
  }
  Eigen::Matrix2d jacobian_;
};

}  // namespace

TEST_CASE("damped Gauss-Newton finds Rosenbrock's minimum from far away", "[solve]") {
  RosenbrockResiduals problem;
  Eigen::VectorXd p(2);
  p << -1.9, 3.0;
  solve::GaussNewtonOptions options;
  options.step_tolerance = 1e-12;
  options.max_iterations = 200;
  const solve::GaussNewtonReport report = solve::solve_gauss_newton(problem, p, options);
  CHECK(report.converged);
  CHECK(p[0] == Approx(1.0).margin(1e-9));
  CHECK(p[1] == Approx(1.0).margin(1e-9));
  CHECK(report.final_energy < 1e-18);
}

namespace {

/// r = atan(x): from |x| > 1.39 the Gauss-Newton step -atan(x) (1 + x^2) overshoots the
/// minimum at 0 to a larger |x|, but half of it lands close to 0.
class Arctangent : public solve::LeastSquaresProblem {
 public:
  double energy(const Eigen::VectorXd& p) override { return std::pow(std::atan(p[0]), 2); }
  double linearize(const Eigen::VectorXd& p, Eigen::VectorXd& gradient) override {
    derivative_ = 1.0 / (1.0 + p[0] * p[0]);
    gradient = Eigen::VectorXd::Constant(1, derivative_ * std::atan(p[0]));
    return energy(p);
  }
  double curvature_scale() const override { return derivative_ * derivative_; }
  double solve_damped(double damping, const Eigen::VectorXd& rhs, Eigen::VectorXd& step) override {
    ++solves;
    step = rhs / (derivative_ * derivative_ + damping);
    return std::pow(derivative_ * step[0], 2);
  }
  int solves = 0;

 private:
  double derivative_ = 1.0;
};

/// Runs solve_gauss_newton on a one-dimensional `problem` from `start` and checks that it
/// converges to the minimum at 0 within `margin`. \return the problem's linear solves
template <class Problem>
int solves_to_zero(Problem& problem, double start, double margin,
                   const solve::GaussNewtonOptions& options, solve::GaussNewtonReport& report) {
  Eigen::VectorXd x = Eigen::VectorXd::Constant(1, start);
  report = solve::solve_gauss_newton(problem, x, options);
  CHECK(report.converged);
  CHECK(std::abs(x[0]) < margin);
  return problem.solves;
}

}  // namespace

TEST_CASE("a rejected Gauss-Newton step is retried shorter before the damping grows", "[solve]") {
  solve::GaussNewtonOptions options;
  options.step_tolerance = 1e-12;
  solve::GaussNewtonReport report;
  Arctangent backtracking, damping_only;
  const int backtracking_solves = solves_to_zero(backtracking, 1.5, 1e-12, options, report);
  CHECK(report.backtracked >= 1);
  options.backtrack_steps = 0;
  const int damping_solves = solves_to_zero(damping_only, 1.5, 1e-12, options, report);
  CHECK(report.backtracked == 0);
  // The same minimum with fewer linear solves: the shortened step replaces rejected ones.
  CHECK(backtracking_solves < damping_solves);
}

namespace {

/// r = (x + 1, lambda x^2 + x - 1) (Dennis and Schnabel): the minimum x = 0 keeps the residual
/// (1, -1), and the second-order term -2 lambda that Gauss-Newton leaves out of its curvature 2
/// makes every undamped step go 1 - lambda times too far for lambda < 0: linear convergence
/// at the rate |lambda|.
class LargeResidual : public solve::LeastSquaresProblem {
 public:
  explicit LargeResidual(double lambda) : lambda_(lambda) {}
  double energy(const Eigen::VectorXd& p) override { return residual(p[0]).squaredNorm(); }
  double linearize(const Eigen::VectorXd& p, Eigen::VectorXd& gradient) override {
    jacobian_ << 1.0, 2.0 * lambda_ * p[0] + 1.0;
    gradient = Eigen::VectorXd::Constant(1, jacobian_.dot(residual(p[0])));
    return energy(p);
  }
  double curvature_scale() const override { return jacobian_.squaredNorm(); }
  double solve_damped(double damping, const Eigen::VectorXd& rhs, Eigen::VectorXd& step) override {
    ++solves;
    step = rhs / (jacobian_.squaredNorm() + damping);
    return std::pow(jacobian_.norm() * step[0], 2);
  }
  int solves = 0;

 private:
  Eigen::Vector2d residual(double x) const { return {x + 1.0, lambda_ * x * x + x - 1.0}; }
  double lambda_;
  Eigen::Vector2d jacobian_;
};

}  // namespace

TEST_CASE("Gauss-Newton tells every tried step, in order, as it took it", "[solve]") {
  solve::GaussNewtonOptions options;
  options.step_tolerance = 1e-12;
  options.backtrack_steps = 0;  // so that the first step from 1.5 is rejected outright
  std::vector<solve::GaussNewtonStep> told;
  options.on_step = [&](const solve::GaussNewtonStep& step) { told.push_back(step); };
  Arctangent problem;
  solve::GaussNewtonReport report;
  solves_to_zero(problem, 1.5, 1e-12, options, report);
  // One call per linear solve, numbered 1, 2, ...
  REQUIRE(static_cast<int>(told.size()) == report.iterations);
  REQUIRE(static_cast<int>(told.size()) == problem.solves);
  int accepted = 0;
  for (std::size_t k = 0; k < told.size(); ++k) {
    CHECK(told[k].iteration == static_cast<int>(k) + 1);
    CHECK(told[k].reach == 1.0);
    if (told[k].outcome == solve::GaussNewtonStep::Outcome::rejected) {
      // The step overshot: the energy stays, and the next try is more damped from there.
      CHECK(told[k].new_energy == told[k].energy);
      CHECK(told[k].gain < 0.0);
      REQUIRE(k + 1 < told.size());
      CHECK(told[k + 1].damping > told[k].damping);
      CHECK(told[k + 1].energy == told[k].energy);
    } else {
      ++accepted;
      CHECK(told[k].new_energy < told[k].energy);
      if (k + 1 < told.size()) CHECK(told[k + 1].energy == told[k].new_energy);
    }
  }
  CHECK(told.front().outcome == solve::GaussNewtonStep::Outcome::rejected);
  CHECK(accepted == report.accepted);
  CHECK(told.back().new_energy == report.final_energy);
}

TEST_CASE("Gauss-Newton shortens steps that overshoot on a large-residual problem", "[solve]") {
  solve::GaussNewtonOptions options;
  options.step_tolerance = 1e-10;
  options.max_iterations = 200;
  options.stagnation_reach = 0;  // the plain run's whole tail, to compare with
  solve::GaussNewtonReport report;
  LargeResidual searched(-0.8), plain(-0.8);
  const int searched_solves = solves_to_zero(searched, 0.5, 1e-7, options, report);
  options.line_search_gain = 0.0;
  const int plain_solves = solves_to_zero(plain, 0.5, 1e-7, options, report);
  // The same minimum in far fewer linear solves than at the rate 0.8 (about 100 for 1e-10).
  CHECK(2 * searched_solves < plain_solves);
}

TEST_CASE("Gauss-Newton stops, not converged, when its steps neither shrink nor gain", "[solve]") {
  // Without the line search, LargeResidual(-0.8) converges at the rate 0.8 towards its
  // minimum energy 2: a long tail of steps that each gain a tiny fraction of the energy.
  solve::GaussNewtonOptions options;
  options.step_tolerance = 1e-10;
  options.line_search_gain = 0.0;
  // Within 40 iterations the rate 0.8 cannot reach the tolerance: the tail stops early.
  options.max_iterations = 40;
  LargeResidual stopped(-0.8), followed(-0.8), converging(-0.8);
  Eigen::VectorXd x = Eigen::VectorXd::Constant(1, 0.5);
  const solve::GaussNewtonReport report = solve::solve_gauss_newton(stopped, x, options);
  CHECK_FALSE(report.converged);
  CHECK(report.stalled);
  CHECK(report.final_energy < 2.0 * (1.0 + 3.0 * options.stagnation_gain));
  CHECK(report.final_energy > 2.0);
  options.stagnation_steps = 0;
  x.setConstant(0.5);
  const solve::GaussNewtonReport tail = solve::solve_gauss_newton(followed, x, options);
  CHECK_FALSE(tail.converged);
  CHECK(tail.iterations == options.max_iterations);
  CHECK(2 * stopped.solves < followed.solves);
  // Within 200 it can, but not within the 10 steps that the reach test looks ahead: the tail
  // stops after the same solves as with 40 iterations.
  options.stagnation_steps = solve::GaussNewtonOptions().stagnation_steps;
  options.max_iterations = 200;
  LargeResidual looked_ahead(-0.8);
  x.setConstant(0.5);
  const solve::GaussNewtonReport short_sight = solve::solve_gauss_newton(looked_ahead, x, options);
  CHECK(short_sight.stalled);
  CHECK(looked_ahead.solves == stopped.solves);
  // Looking as far ahead as the iterations allow, the same tail runs on and converges.
  options.stagnation_reach = 0;
  x.setConstant(0.5);
  const solve::GaussNewtonReport long_run = solve::solve_gauss_newton(converging, x, options);
  CHECK(long_run.converged);
  CHECK(std::abs(x[0]) < 1e-7);
}
