#include "spline/spline_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/clock.h"
#include "common/error.h"
#include "geodesic/rigid_gauge.h"
#include "solve/gradient_descent.h"
#include "solve/lbfgs.h"
#include "solve/truncated_newton.h"

namespace shellspline::spline {
namespace {

/// The spline energy as the optimisers see it, with the midpoint preconditioner, the exact
/// Hessian and timers.
class SplineProblem final : public solve::CurvatureProblem {
 public:
  SplineProblem(SplineEnergy& energy, bool precondition)
      : energy_(energy), precondition_(precondition) {}

  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) override {
    const double value = energy_.evaluate(x, gradient);
    if (evaluations_++ == 0) first_spline_energy_ = energy_.spline_energy();
    // The preconditioner and the Hessian use the factorizations of the last evaluation with
    // gradient; the optimisers ask for them at that point only.
    return value;
  }
  bool precondition(const Eigen::VectorXd& r, Eigen::VectorXd& z) override {
    if (!precondition_) return false;
    const auto start = std::chrono::steady_clock::now();
    z = energy_.midpoint_preconditioner(r);
    precondition_seconds_ += seconds_since(start);
    return true;
  }
  void prepare_model(const Eigen::VectorXd&) override {
    const auto start = std::chrono::steady_clock::now();
    energy_.prepare_hessian();
    hessian_seconds_ += seconds_since(start);
  }
  Eigen::VectorXd model_product(const Eigen::VectorXd& v) override {
    const auto start = std::chrono::steady_clock::now();
    Eigen::VectorXd product = energy_.hessian_product(v);
    product_seconds_ += seconds_since(start);
    return product;
  }

  double first_spline_energy() const { return first_spline_energy_; }
  double hessian_seconds() const { return hessian_seconds_; }
  double product_seconds() const { return product_seconds_; }
  double precondition_seconds() const { return precondition_seconds_; }

 private:
  SplineEnergy& energy_;
  bool precondition_;
  int evaluations_ = 0;
  double first_spline_energy_ = 0.0;
  double hessian_seconds_ = 0.0, product_seconds_ = 0.0, precondition_seconds_ = 0.0;
};

}  // namespace

std::string to_string(Optimizer optimizer) {
  switch (optimizer) {
    case Optimizer::newton:
      return "newton";
    case Optimizer::lbfgs:
      return "lbfgs";
    case Optimizer::gradient_descent:
      break;
  }
  return "gradient-descent";
}

Optimizer parse_optimizer(const std::string& word) {
  if (word == "newton") return Optimizer::newton;
  if (word == "lbfgs") return Optimizer::lbfgs;
  if (word == "gradient-descent") return Optimizer::gradient_descent;
  throw Error(ExitCode::usage, "--optimizer",
              "'" + word + "' is not newton, lbfgs or gradient-descent");
}

SplineReport minimize_spline(const shells::DeformationEnergy& energy, const SplineFrames& frames,
                             std::vector<Eigen::VectorXd>& shells,
                             const std::vector<std::uint32_t>& fixed_vertices,
                             const SplineOptions& options, const SplineMonitor& monitor) {
  const auto start = std::chrono::steady_clock::now();
  SplineReport report;
  const std::vector<Eigen::VectorXd> initial = shells;
  // Step 1: the energy over the free coordinates.
  SplineEnergy spline(energy, frames, shells, fixed_vertices, options.energy);
  SplineProblem problem(spline, options.precondition);

  // Step 2: the minimisation (nothing to do without free shells: F_K is then just evaluated).
  Eigen::VectorXd x = spline.free_values();
  if (spline.unknowns() == 0) {
    report.optimizer.value = spline.evaluate(x, nullptr);
    report.optimizer.converged = std::isfinite(report.optimizer.value);
    report.optimizer.evaluations = 1;
    report.optimizer.stop_reason =
        report.optimizer.converged ? "nothing to optimise" : "a midpoint solve failed";
    report.initial_spline_energy = spline.spline_energy();
  } else {
    const solve::GradientMonitor gradient_monitor = [&](int iteration, double value,
                                                        double gradient_norm, double) {
      if (monitor) monitor(iteration, value, gradient_norm);
    };
    switch (options.optimizer) {
      case Optimizer::newton: {
        // The first trust radius: every free vertex moved by a tenth of the shells' RMS radius
        // (steps of the whole size of a shell leave the region where the model holds).
        solve::GradientOptions newton_options = options.gradient;
        if (options.first_radius > 0.0) {
          const auto first_held = static_cast<std::size_t>(
              std::find(frames.held.begin(), frames.held.end(), 1) - frames.held.begin());
          const Eigen::VectorXd& held = shells[first_held < shells.size() ? first_held : 0];
          const Eigen::Index vertices = held.size() / 3;
          const Eigen::Vector3d centroid = held.reshaped(3, vertices).rowwise().mean();
          const double rms_radius =
              std::sqrt((held.reshaped(3, vertices).colwise() - centroid).squaredNorm() /
                        static_cast<double>(vertices));
          newton_options.initial_radius = options.first_radius * rms_radius *
                                          std::sqrt(static_cast<double>(spline.unknowns()) / 3.0);
        }
        const solve::TruncatedNewtonReport newton =
            solve::minimize_truncated_newton(problem, x, newton_options, gradient_monitor);
        report.optimizer = newton;
        report.hessian_products = newton.inner_iterations;
        break;
      }
      case Optimizer::lbfgs:
        report.optimizer = solve::minimize_lbfgs(problem, x, options.gradient, gradient_monitor);
        break;
      case Optimizer::gradient_descent:
        report.optimizer =
            solve::minimize_gradient_descent(problem, x, options.gradient, gradient_monitor);
        break;
    }
    report.initial_spline_energy = problem.first_spline_energy();
    // The optimiser returns its best iterate, which need not be the last one evaluated.
    if (!(spline.free_values() == x)) spline.evaluate(x, nullptr);
  }

  // Step 3: the result, each free shell moved rigidly to its initial guess's moments.
  shells = spline.shells();
  if (energy.rigid_motion_invariant() && fixed_vertices.empty())
    for (std::size_t k = 0; k < frames.count; ++k)
      if (!frames.held[k]) geodesic::align_moments(shells[k], initial[k]);
  report.spline_energy = spline.spline_energy();
  report.path_energy = spline.path_energy();
  report.statistics = spline.statistics();
  report.hessian_seconds = problem.hessian_seconds();
  report.product_seconds = problem.product_seconds();
  report.precondition_seconds = problem.precondition_seconds();
  report.seconds = seconds_since(start);
  return report;
}

}  // namespace shellspline::spline
