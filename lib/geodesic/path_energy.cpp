#include "geodesic/path_energy.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace shellspline::geodesic {

PathEnergyProblem::PathEnergyProblem(const shells::DeformationEnergy& energy, Eigen::VectorXd start,
                                     Eigen::VectorXd end, std::vector<Eigen::VectorXd> interior,
                                     std::vector<std::vector<int>> free, double scale)
    : energy_(energy),
      start_(std::move(start)),
      end_(std::move(end)),
      interior_(std::move(interior)),
      free_(std::move(free)),
      scale_(scale) {
  if (interior_.empty() || interior_.size() != free_.size())
    throw Error(ExitCode::other, "path energy",
                "needs one free-coordinate list per interior shell");
  offset_.assign(interior_.size() + 1, 0);
  for (std::size_t k = 0; k < interior_.size(); ++k)
    offset_[k + 1] = offset_[k] + static_cast<Eigen::Index>(free_[k].size());
  build_pattern();
}

const Eigen::VectorXd& PathEnergyProblem::shell(std::size_t k) const {
  if (k == 0) return start_;
  if (k == interior_.size() + 1) return end_;
  return interior_[k - 1];
}

void PathEnergyProblem::build_pattern() {
  const Eigen::SparseMatrix<double>& lower = energy_.lower_pattern();
  const Eigen::SparseMatrix<double>& full = energy_.full_pattern();
  const std::size_t shells = interior_.size();
  const Eigen::Index n = offset_.back();
  const auto dimension = static_cast<std::size_t>(energy_.dimension());
  // position[k][c]: index of coordinate c among shell k's free coordinates, or -1.
  std::vector<std::vector<int>> position(shells, std::vector<int>(dimension, -1));
  for (std::size_t k = 0; k < shells; ++k)
    for (std::size_t i = 0; i < free_[k].size(); ++i)
      position[k][static_cast<std::size_t>(free_[k][i])] = static_cast<int>(i);

  // Step 1: column by column, the rows of the diagonal block, then of the coupling block to the
  // next shell; remember where each entry's value comes from.
  std::vector<int> outer(static_cast<std::size_t>(n) + 1, 0);
  std::vector<int> inner;
  diagonal_map_.assign(shells, {});
  coupling_map_.assign(shells > 0 ? shells - 1 : 0, {});
  for (std::size_t k = 0; k < shells; ++k) {
    for (std::size_t i = 0; i < free_[k].size(); ++i) {
      const int c = free_[k][i];
      for (int j = lower.outerIndexPtr()[c]; j < lower.outerIndexPtr()[c + 1]; ++j) {
        const int row = position[k][static_cast<std::size_t>(lower.innerIndexPtr()[j])];
        if (row < 0) continue;
        diagonal_map_[k].emplace_back(static_cast<int>(inner.size()), j);
        inner.push_back(static_cast<int>(offset_[k]) + row);
      }
      if (k + 1 < shells) {
        // Column c of W_,21[s_k, s_{k+1}] is row c of W_,12: the rows r of the (symmetric)
        // full pattern's column c, each found in W_,12's column r.
        for (int j = full.outerIndexPtr()[c]; j < full.outerIndexPtr()[c + 1]; ++j) {
          const int r = full.innerIndexPtr()[j];
          const int row = position[k + 1][static_cast<std::size_t>(r)];
          if (row < 0) continue;
          const int* begin = full.innerIndexPtr() + full.outerIndexPtr()[r];
          const int* end = full.innerIndexPtr() + full.outerIndexPtr()[r + 1];
          const int* found = std::lower_bound(begin, end, c);
          if (found == end || *found != c)
            throw Error(ExitCode::other, "path energy",
                        "the energy's full pattern is not symmetric");
          coupling_map_[k].emplace_back(static_cast<int>(inner.size()),
                                        static_cast<int>(found - full.innerIndexPtr()));
          inner.push_back(static_cast<int>(offset_[k + 1]) + row);
        }
      }
      outer[static_cast<std::size_t>(offset_[k]) + i + 1] = static_cast<int>(inner.size());
    }
  }
  pattern_.resize(n, n);
  pattern_.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), pattern_.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), pattern_.innerIndexPtr());
  std::fill(pattern_.valuePtr(), pattern_.valuePtr() + inner.size(), 0.0);
}

Eigen::VectorXd PathEnergyProblem::free_values() const {
  Eigen::VectorXd x(offset_.back());
  for (std::size_t k = 0; k < interior_.size(); ++k)
    for (std::size_t i = 0; i < free_[k].size(); ++i)
      x[offset_[k] + static_cast<Eigen::Index>(i)] = interior_[k][free_[k][i]];
  return x;
}

void PathEnergyProblem::set_free_values(const Eigen::VectorXd& x) {
  for (std::size_t k = 0; k < interior_.size(); ++k)
    for (std::size_t i = 0; i < free_[k].size(); ++i)
      interior_[k][free_[k][i]] = x[offset_[k] + static_cast<Eigen::Index>(i)];
}

std::vector<double> PathEnergyProblem::step_energies() const {
  std::vector<double> energies(interior_.size() + 1);
  for (std::size_t k = 1; k <= interior_.size() + 1; ++k)
    energies[k - 1] = energy_.value(shell(k - 1), shell(k));
  return energies;
}

double PathEnergyProblem::value(const Eigen::VectorXd& x) {
  set_free_values(x);
  double sum = 0.0;
  for (const double w : step_energies()) sum += w;
  return scale_ * sum;
}

double PathEnergyProblem::derivatives(const Eigen::VectorXd& x, Eigen::VectorXd& gradient,
                                      Eigen::SparseMatrix<double>& hessian_lower) {
  set_free_values(x);
  shells::reset_to_pattern(hessian_lower, pattern_);
  gradient.setZero(offset_.back());
  double* values = hessian_lower.valuePtr();
  const std::size_t shells = interior_.size();
  double sum = 0.0;
  double force_sum = 0.0;
  // Step k couples interior shells k - 1 (first argument) and k (second), numbered from 1.
  for (std::size_t step = 1; step <= shells + 1; ++step) {
    const bool first_free = step >= 2;
    const bool second_free = step <= shells;
    unsigned parts = shells::part_value;
    if (first_free) parts |= shells::part_gradient_1 | shells::part_hessian_11;
    if (second_free) parts |= shells::part_gradient_2 | shells::part_hessian_22;
    if (first_free && second_free) parts |= shells::part_hessian_12;
    energy_.evaluate(shell(step - 1), shell(step), parts, evaluation_);
    sum += evaluation_.value;
    if (first_free) {
      const std::size_t k = step - 2;
      for (std::size_t i = 0; i < free_[k].size(); ++i) {
        const double force = scale_ * evaluation_.gradient_1[free_[k][i]];
        gradient[offset_[k] + static_cast<Eigen::Index>(i)] += force;
        force_sum += force * force;
      }
      const double* source = evaluation_.hessian_11.valuePtr();
      for (const auto& [to, from] : diagonal_map_[k]) values[to] += scale_ * source[from];
    }
    if (second_free) {
      const std::size_t k = step - 1;
      for (std::size_t i = 0; i < free_[k].size(); ++i) {
        const double force = scale_ * evaluation_.gradient_2[free_[k][i]];
        gradient[offset_[k] + static_cast<Eigen::Index>(i)] += force;
        force_sum += force * force;
      }
      const double* source = evaluation_.hessian_22.valuePtr();
      for (const auto& [to, from] : diagonal_map_[k]) values[to] += scale_ * source[from];
    }
    if (first_free && second_free) {
      const double* source = evaluation_.hessian_12.valuePtr();
      for (const auto& [to, from] : coupling_map_[step - 2]) values[to] += scale_ * source[from];
    }
  }
  gradient_scale_ = std::sqrt(force_sum);
  return scale_ * sum;
}

}  // namespace shellspline::geodesic
