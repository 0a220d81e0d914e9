#include "geodesic/discrete_geodesic.h"

#include "common/error.h"
#include "geodesic/path_energy.h"
#include "geodesic/rigid_gauge.h"

namespace shellspline::geodesic {

std::vector<Eigen::VectorXd> linear_path(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                         int steps) {
  std::vector<Eigen::VectorXd> path;
  for (int k = 1; k < steps; ++k) {
    const double t = static_cast<double>(k) / steps;
    path.push_back((1.0 - t) * a + t * b);
  }
  return path;
}

GeodesicSolution discrete_geodesic(const shells::DeformationEnergy& energy,
                                   const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                   std::vector<Eigen::VectorXd> initial,
                                   const std::vector<std::uint32_t>& fixed_vertices,
                                   const solve::NewtonOptions& options,
                                   const solve::NewtonMonitor& monitor) {
  if (initial.empty())
    throw Error(ExitCode::other, "discrete geodesic", "needs at least one interior shell");
  const auto steps = static_cast<double>(initial.size() + 1);
  const bool invariant = energy.rigid_motion_invariant();
  // Step 1: the gauge of every interior shell, chosen on its initial guess.
  std::vector<std::vector<int>> free;
  for (const Eigen::VectorXd& shell : initial)
    free.push_back(free_coordinates(shell, fixed_vertices, invariant));
  const std::vector<Eigen::VectorXd> references = initial;
  // Step 2: Newton on the whole path.
  PathEnergyProblem problem(energy, a, b, std::move(initial), std::move(free), steps);
  Eigen::VectorXd x = problem.free_values();
  solve::NewtonSolver newton;
  GeodesicSolution solution;
  solution.report = newton.minimize(problem, x, options, monitor);
  problem.set_free_values(x);
  // Step 3: the moment constraints, by a rigid motion of each shell (W does not change).
  if (invariant && fixed_vertices.empty())
    for (std::size_t k = 0; k < references.size(); ++k)
      align_moments(problem.interior()[k], references[k]);
  solution.step_energies = problem.step_energies();
  for (const double w : solution.step_energies) solution.path_energy += steps * w;
  solution.shells.push_back(a);
  for (const Eigen::VectorXd& shell : problem.interior()) solution.shells.push_back(shell);
  solution.shells.push_back(b);
  return solution;
}

MidpointSolver::MidpointSolver(const shells::DeformationEnergy& energy,
                               std::vector<std::uint32_t> fixed_vertices)
    : energy_(energy), fixed_vertices_(std::move(fixed_vertices)) {}

solve::NewtonReport MidpointSolver::solve(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                          Eigen::VectorXd& s, const solve::NewtonOptions& options) {
  const bool invariant = energy_.rigid_motion_invariant();
  if (free_.empty()) free_ = geodesic::free_coordinates(s, fixed_vertices_, invariant);
  const Eigen::VectorXd reference = s;
  PathEnergyProblem problem(energy_, a, b, {s}, {free_}, 1.0);
  Eigen::VectorXd x = problem.free_values();
  const solve::NewtonReport report = newton_.minimize(problem, x, options);
  problem.set_free_values(x);
  s = problem.interior()[0];
  if (invariant && fixed_vertices_.empty()) align_moments(s, reference);
  factorized_ = false;
  return report;
}

bool MidpointSolver::factorize(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                               const Eigen::VectorXd& s) {
  if (free_.empty())
    free_ = geodesic::free_coordinates(s, fixed_vertices_, energy_.rigid_motion_invariant());
  PathEnergyProblem problem(energy_, a, b, {s}, {free_}, 1.0);
  Eigen::VectorXd gradient;
  Eigen::SparseMatrix<double> hessian;
  problem.derivatives(problem.free_values(), gradient, hessian);
  factorized_ = newton_.factorize(hessian);
  return factorized_;
}

Eigen::VectorXd MidpointSolver::solve_hessian(const Eigen::VectorXd& rhs) const {
  if (!factorized_)
    throw Error(ExitCode::other, "geodesic midpoint", "no factorization to solve with");
  Eigen::VectorXd reduced(static_cast<Eigen::Index>(free_.size()));
  for (std::size_t i = 0; i < free_.size(); ++i)
    reduced[static_cast<Eigen::Index>(i)] = rhs[free_[i]];
  const Eigen::VectorXd solution = newton_.solve(reduced);
  Eigen::VectorXd out = Eigen::VectorXd::Zero(rhs.size());
  for (std::size_t i = 0; i < free_.size(); ++i)
    out[free_[i]] = solution[static_cast<Eigen::Index>(i)];
  return out;
}

}  // namespace shellspline::geodesic
