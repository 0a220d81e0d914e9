#include "spline/spline_energy.h"

#include <Eigen/Dense>

#include <chrono>
#include <cmath>
#include <limits>

#include "common/clock.h"
#include "common/error.h"
#include "common/parallel.h"
#include "geodesic/path_energy.h"
#include "geodesic/rigid_gauge.h"
#include "solve/sparse_cholesky.h"

namespace shellspline::spline {
namespace {

/// Shells below this dimension are handled one term after the other: a parallel region costs
/// more than their midpoint solves (and much more on a loaded machine, where a barrier waits
/// for a descheduled thread).
constexpr std::size_t parallel_dimension = 1000;

/// body(i) for i in [0, count): in parallel for large shells, else in order. Every call writes
/// only its own outputs, so the results do not depend on the thread count.
template <typename Body>
void for_each(std::size_t count, std::size_t dimension, const Body& body) {
  if (dimension >= parallel_dimension)
    parallel_for_dynamic(count, body);
  else
    for (std::size_t i = 0; i < count; ++i) body(i);
}

/// out = (plus - minus) / width, entry by entry over the Hessian blocks (one pattern).
void difference_quotient(const shells::EnergyEvaluation& plus,
                         const shells::EnergyEvaluation& minus, double width,
                         shells::EnergyEvaluation& out) {
  const auto quotient = [&](const Eigen::SparseMatrix<double>& a,
                            const Eigen::SparseMatrix<double>& b, Eigen::SparseMatrix<double>& c) {
    c = a;
    for (Eigen::Index i = 0; i < c.nonZeros(); ++i)
      c.valuePtr()[i] = (a.valuePtr()[i] - b.valuePtr()[i]) / width;
  };
  quotient(plus.hessian_11, minus.hessian_11, out.hessian_11);
  quotient(plus.hessian_22, minus.hessian_22, out.hessian_22);
  quotient(plus.hessian_12, minus.hessian_12, out.hessian_12);
}

/// The root-mean-square distance of a shell's vertices from their centroid: its size.
double shell_size(const Eigen::VectorXd& shell) {
  const auto points =
      Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>>(shell.data(), 3, shell.size() / 3);
  const Eigen::Vector3d centre = points.rowwise().mean();
  return std::sqrt((points.colwise() - centre).squaredNorm() / static_cast<double>(points.cols()));
}

/// True when holding the coordinates not in `free` (sorted) removes every rigid motion of
/// `shell`: the six infinitesimal motions restricted to the held coordinates are independent.
bool fixes_rigid_motions(const Eigen::VectorXd& shell, const std::vector<int>& free) {
  const Eigen::Index vertices = shell.size() / 3;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (Eigen::Index v = 0; v < vertices; ++v) centre += shell.segment<3>(3 * v);
  centre /= static_cast<double>(vertices);
  std::vector<Eigen::Index> held;
  std::size_t next_free = 0;
  for (Eigen::Index i = 0; i < shell.size(); ++i) {
    if (next_free < free.size() && free[next_free] == i)
      ++next_free;
    else
      held.push_back(i);
  }
  if (held.size() < 6) return false;
  Eigen::MatrixXd motions(static_cast<Eigen::Index>(held.size()), 6);
  for (std::size_t r = 0; r < held.size(); ++r) {
    const Eigen::Index axis = held[r] % 3, v = held[r] / 3;
    const Eigen::Vector3d arm = shell.segment<3>(3 * v) - centre;
    for (int c = 0; c < 3; ++c) {
      motions(static_cast<Eigen::Index>(r), c) = axis == c ? 1.0 : 0.0;
      // Rotation about axis c: e_c x arm.
      motions(static_cast<Eigen::Index>(r), 3 + c) = Eigen::Vector3d::Unit(c).cross(arm)[axis];
    }
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(motions);
  const Eigen::VectorXd sigma = svd.singularValues();
  return sigma[5] > 1e-3 * sigma[0];
}

Eigen::VectorXd symmetric_product(const Eigen::SparseMatrix<double>& lower,
                                  const Eigen::VectorXd& v) {
  return lower.selfadjointView<Eigen::Lower>() * v;
}

}  // namespace

/// The term W[s_k, s~_k] of one frame k: its midpoint on a fixed slice, the factorization of
/// the midpoint Hessian there, and what the gradient and Hessian products need.
struct SplineEnergy::Term {
  std::size_t frame = 0, previous = 0, next = 0;
  std::vector<int> free;         ///< the midpoint's free coordinates (its slice), sorted
  solve::SparseCholesky factor;  ///< A_k on the free coordinates (at `midpoint` when factorized)
  bool factorized = false;
  Eigen::VectorXd midpoint;  ///< s~_k of the last successful solve
  double floor = 0.0;        ///< the rounding floor of |gradient| / forces a solve met, or 0
  double value = 0.0;        ///< W[s_k, s~_k]
  shells::EnergyEvaluation at_shell;  ///< W[s_k, s~_k]: value, W_,1, W_,2
  /// W_,12[s_{k-1}, s~_k] (rows s_{k-1}) and W_,12[s~_k, s_{k+1}] (rows s~_k).
  shells::EnergyEvaluation before, after;
  Eigen::VectorXd adjoint;  ///< p_k of eq. 16 (0 on the held coordinates)
  /// The couplings and `factor` belong to these neighbours and `midpoint`.
  bool linearized = false;
  Eigen::VectorXd previous_shell, next_shell;
  int solves = 0, iterations = 0;  ///< of the last evaluation
  double midpoint_seconds = 0.0, adjoint_seconds = 0.0;
  /// For hessian_product: the Hessian blocks of W[s_k, s~_k], and p_k . D^3 of W[s_{k-1}, s~_k]
  /// and W[s~_k, s_{k+1}] (the derivative of their Hessian blocks along p_k in s~_k).
  shells::EnergyEvaluation at_shell_hessian, curvature_before, curvature_after;
  /// The midpoint's own block of both, summed: W_,22[s_k, s~_k] and the curvatures' s~_k blocks.
  Eigen::SparseMatrix<double> midpoint_block;

  /// A_k^{-1} rhs on the free coordinates (held coordinates of rhs ignored, of the result 0).
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs) const {
    Eigen::VectorXd reduced(static_cast<Eigen::Index>(free.size()));
    for (std::size_t i = 0; i < free.size(); ++i)
      reduced[static_cast<Eigen::Index>(i)] = rhs[free[i]];
    const Eigen::VectorXd solution = factor.solve(reduced);
    Eigen::VectorXd out = Eigen::VectorXd::Zero(rhs.size());
    for (std::size_t i = 0; i < free.size(); ++i)
      out[free[i]] = solution[static_cast<Eigen::Index>(i)];
    return out;
  }
};

SplineEnergy::SplineEnergy(const shells::DeformationEnergy& energy, SplineFrames frames,
                           std::vector<Eigen::VectorXd> shells,
                           std::vector<std::uint32_t> fixed_vertices,
                           const SplineEnergyOptions& options)
    : energy_(energy),
      frames_(std::move(frames)),
      shells_(std::move(shells)),
      fixed_vertices_(std::move(fixed_vertices)),
      options_(options) {
  const std::size_t count = frames_.count;
  if (shells_.size() != count || frames_.held.size() != count)
    throw Error(ExitCode::other, "spline energy", "one shell and one flag per frame needed");
  if (frames_.periodic ? count < 3 : count < 2)
    throw Error(ExitCode::other, "spline energy",
                frames_.periodic ? "a periodic spline needs at least 3 frames"
                                 : "a spline needs at least 2 frames");
  for (const Eigen::VectorXd& shell : shells_)
    if (static_cast<std::size_t>(shell.size()) != energy_.dimension())
      throw Error(ExitCode::other, "spline energy", "shell of the wrong size");
  // Step 1: the slice of every frame: one for all (chosen on the first held shell) when it
  // fixes the rigid motions of every frame's initial shell, else each frame's own; the
  // unknowns, frame by frame.
  const bool invariant = energy_.rigid_motion_invariant();
  std::size_t first_held = 0;
  while (first_held + 1 < count && !frames_.held[first_held]) ++first_held;
  const std::vector<int> common =
      geodesic::free_coordinates(shells_[first_held], fixed_vertices_, invariant);
  bool shared = true;
  if (invariant && fixed_vertices_.empty())
    for (std::size_t k = 0; k < count && shared; ++k)
      shared = fixes_rigid_motions(shells_[k], common);
  std::vector<std::vector<int>> slice(count);
  free_.assign(count, {});
  offset_.assign(count + 1, 0);
  for (std::size_t k = 0; k < count; ++k) {
    slice[k] = shared ? common : geodesic::free_coordinates(shells_[k], fixed_vertices_, invariant);
    if (!frames_.held[k]) free_[k] = slice[k];
    offset_[k + 1] = offset_[k] + static_cast<Eigen::Index>(free_[k].size());
  }
  // Step 2: the terms, each midpoint warm started at its own shell, on that shell's slice.
  term_at_frame_.assign(count, -1);
  for (std::size_t k = 0; k < count; ++k) {
    const bool interior = frames_.periodic || (k > 0 && k + 1 < count);
    if (!interior) continue;
    auto term = std::make_unique<Term>();
    term->frame = k;
    term->previous = (k + count - 1) % count;
    term->next = (k + 1) % count;
    term->free = slice[k];
    term->midpoint = shells_[k];
    term_at_frame_[k] = static_cast<int>(terms_.size());
    term_frame_.push_back(k);
    terms_.push_back(std::move(term));
  }
  // Step 3: the time operator of the preconditioner, when every free frame has one slice.
  bool one_slice = options_.couple_time;
  for (std::size_t k = 0; k < count; ++k)
    if (!free_[k].empty()) {
      if (!free_frames_.empty() && free_[k] != free_[free_frames_.front()]) one_slice = false;
      free_frames_.push_back(k);
    }
  if (one_slice && !free_frames_.empty()) time_inverse_ = time_operator().inverse();
}

SplineEnergy::~SplineEnergy() = default;

Eigen::VectorXd SplineEnergy::free_values() const {
  Eigen::VectorXd x(offset_.back());
  for (std::size_t k = 0; k < frames_.count; ++k)
    for (std::size_t i = 0; i < free_[k].size(); ++i)
      x[offset_[k] + static_cast<Eigen::Index>(i)] = shells_[k][free_[k][i]];
  return x;
}

void SplineEnergy::set_free_values(const Eigen::VectorXd& x) {
  if (x.size() != offset_.back())
    throw Error(ExitCode::other, "spline energy", "wrong number of unknowns");
  for (std::size_t k = 0; k < frames_.count; ++k)
    for (std::size_t i = 0; i < free_[k].size(); ++i)
      shells_[k][free_[k][i]] = x[offset_[k] + static_cast<Eigen::Index>(i)];
}

bool SplineEnergy::solve_midpoint(Term& term, const Eigen::VectorXd& guess,
                                  Eigen::VectorXd& midpoint, Eigen::SparseMatrix<double>& hessian) {
  const Eigen::VectorXd& a = shells_[term.previous];
  const Eigen::VectorXd& b = shells_[term.next];
  geodesic::PathEnergyProblem problem(energy_, a, b, {guess}, {term.free}, 1.0);
  Eigen::VectorXd x = problem.free_values(), gradient, step, trial;
  double value = problem.derivatives(x, gradient, hessian);
  double norm = gradient.norm();
  const double scale = std::max(norm, problem.gradient_scale());
  // The rounding floor met before (relative to the forces) is the target from then on: a step
  // that only confirms it would be wasted.
  const double target = std::max(options_.midpoint_tolerance, 2.0 * term.floor) * scale;
  const double floor = options_.midpoint_floor_tolerance * scale;
  const double rounding = 16.0 * std::numeric_limits<double>::epsilon();
  double previous_norm = std::numeric_limits<double>::infinity();
  for (int iteration = 0;; ++iteration) {
    if (!std::isfinite(value) || !std::isfinite(norm)) return false;
    // Converged at the tolerance, or at the rounding floor: a step that no longer halves |g|.
    if (norm <= target) break;
    if (norm <= floor && norm > 0.5 * previous_norm) {
      term.floor = std::min(norm / scale, options_.midpoint_floor_tolerance);
      break;
    }
    if (iteration >= options_.midpoint_max_iterations) return false;
    // Step 1: the Newton step, with the smallest diagonal shift (from 1e-8 of the mean
    // diagonal, growing tenfold) that makes the Hessian positive definite where it is not.
    if (!term.factor.analyzed()) term.factor.analyze(hessian);
    double shift = 0.0;
    bool factorized = term.factor.factorize(hessian);
    for (int attempt = 0; !factorized && attempt < 20; ++attempt) {
      if (shift == 0.0) shift = 1e-8 * hessian.diagonal().cwiseAbs().mean();
      shift *= 10.0;
      factorized = term.factor.factorize(hessian, shift);
    }
    if (!factorized) return false;
    step = -term.factor.solve(gradient);
    const double slope = gradient.dot(step);
    if (!(slope < 0.0)) return false;
    // Step 2: Armijo backtracking; a decrease below the rounding of f counts as none.
    double length = 1.0;
    bool accepted = false;
    for (int backtrack = 0; backtrack < 40 && !accepted; ++backtrack, length *= 0.5) {
      trial = x + length * step;
      const double trial_value = problem.value(trial);
      accepted = std::isfinite(trial_value) &&
                 trial_value <= value + 1e-4 * length * slope + rounding * std::abs(value);
    }
    if (!accepted) return false;
    x = trial;
    previous_norm = norm;
    value = problem.derivatives(x, gradient, hessian);
    norm = gradient.norm();
    ++term.iterations;
  }
  problem.set_free_values(x);
  midpoint = problem.interior()[0];
  return true;
}

bool SplineEnergy::solve_term(Term& term, bool want_gradient) {
  const Eigen::VectorXd& a = shells_[term.previous];
  const Eigen::VectorXd& b = shells_[term.next];
  const auto start = std::chrono::steady_clock::now();
  term.solves = term.iterations = 0;
  // Step 1: the midpoint on the term's slice from a warm start: the last midpoint moved to
  // first order when its linearization is at hand, else (or when that fails) the last midpoint.
  const bool predict = options_.predict_midpoints && term.linearized;
  term.linearized = false;
  Eigen::VectorXd midpoint;
  Eigen::SparseMatrix<double> hessian;  // A_k at the midpoint, where Newton stopped
  bool solved = false;
  for (int attempt = predict ? 0 : 1; attempt < 2 && !solved; ++attempt) {
    Eigen::VectorXd guess = term.midpoint;
    if (attempt == 0)
      guess -= term.solve(term.before.hessian_12.transpose() * (a - term.previous_shell) +
                          term.after.hessian_12 * (b - term.next_shell));
    ++term.solves;
    solved = solve_midpoint(term, guess, midpoint, hessian);
  }
  term.midpoint_seconds = seconds_since(start);
  term.factorized = false;
  if (!solved) return false;
  term.midpoint = std::move(midpoint);

  // Step 2: W[s_k, s~_k]; for the gradient also the factorization of A_k at the midpoint, the
  // adjoint p_k (A_k p_k = -W_,2[s_k, s~_k]^T) and the couplings to the neighbours.
  const Eigen::VectorXd& shell = shells_[term.frame];
  if (!want_gradient) {
    term.value = energy_.value(shell, term.midpoint);
    return std::isfinite(term.value);
  }
  const auto adjoint_start = std::chrono::steady_clock::now();
  if (!term.factor.analyzed()) term.factor.analyze(hessian);
  term.factorized = term.factor.factorize(hessian);
  if (!term.factorized) return false;
  energy_.evaluate(shell, term.midpoint,
                   shells::part_value | shells::part_gradient_1 | shells::part_gradient_2,
                   term.at_shell);
  term.value = term.at_shell.value;
  term.adjoint = term.solve(-term.at_shell.gradient_2);
  energy_.evaluate(a, term.midpoint, shells::part_hessian_12, term.before);
  energy_.evaluate(term.midpoint, b, shells::part_hessian_12, term.after);
  term.previous_shell = a;
  term.next_shell = b;
  term.linearized = true;
  term.adjoint_seconds = seconds_since(adjoint_start);
  return std::isfinite(term.value) && term.adjoint.allFinite();
}

double SplineEnergy::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd* gradient) {
  set_free_values(x);
  ++statistics_.evaluations;
  const bool want_gradient = gradient != nullptr;
  // Step 1: every term's midpoint (and adjoint), in parallel; each writes only its own term.
  std::vector<char> solved(terms_.size(), 0);
  for_each(terms_.size(), energy_.dimension(),
           [&](std::size_t t) { solved[t] = solve_term(*terms_[t], want_gradient) ? 1 : 0; });
  bool all_solved = true;
  for (std::size_t t = 0; t < terms_.size(); ++t) {
    statistics_.midpoint_solves += terms_[t]->solves;
    statistics_.midpoint_iterations += terms_[t]->iterations;
    statistics_.midpoint_seconds += terms_[t]->midpoint_seconds;
    statistics_.adjoint_seconds += terms_[t]->adjoint_seconds;
    if (!solved[t]) {
      ++statistics_.midpoint_failures;
      all_solved = false;
    }
  }
  if (!all_solved) return std::numeric_limits<double>::infinity();

  // Step 2: the value, summed in term order.
  const double steps = static_cast<double>(frames_.steps());
  const double scale = 4.0 * steps * steps * steps;
  double sum = 0.0;
  for (const auto& term : terms_) sum += term->value;
  spline_energy_ = scale * sum;
  double value = spline_energy_;

  // Step 3: the sigma E_K part, step by step (step i joins frames i and i + 1).
  const std::size_t step_count = frames_.steps();
  std::vector<shells::EnergyEvaluation> step_terms(options_.sigma > 0.0 ? step_count : 0);
  if (options_.sigma > 0.0) {
    const unsigned parts = shells::part_value | (want_gradient ? shells::part_gradients : 0u);
    for_each(step_count, energy_.dimension(), [&](std::size_t i) {
      energy_.evaluate(shells_[i], shells_[(i + 1) % frames_.count], parts, step_terms[i]);
    });
    double path_sum = 0.0;
    for (const shells::EnergyEvaluation& e : step_terms) path_sum += e.value;
    value += options_.sigma * steps * path_sum;
  }
  if (!want_gradient) return value;

  // Step 4: the gradient of every free shell (eq. 17): its own term's W_,1 plus the adjoint
  // couplings through the midpoints of its neighbours' terms.
  const auto n = static_cast<Eigen::Index>(energy_.dimension());
  std::vector<Eigen::VectorXd> full(frames_.count);
  for_each(frames_.count, energy_.dimension(), [&](std::size_t k) {
    if (free_[k].empty()) return;
    full[k] = Eigen::VectorXd::Zero(n);
    if (term_at_frame_[k] >= 0)
      full[k] += terms_[static_cast<std::size_t>(term_at_frame_[k])]->at_shell.gradient_1;
    for (const auto& term : terms_) {
      if (term->next == k) full[k] += term->after.hessian_12.transpose() * term->adjoint;
      if (term->previous == k) full[k] += term->before.hessian_12 * term->adjoint;
    }
    full[k] *= scale;
    if (options_.sigma > 0.0) {
      const double weight = options_.sigma * steps;
      if (frames_.periodic || k > 0)
        full[k] += weight * step_terms[(k + frames_.count - 1) % frames_.count].gradient_2;
      if (frames_.periodic || k + 1 < frames_.count) full[k] += weight * step_terms[k].gradient_1;
    }
  });
  *gradient = gather(full);
  return value;
}

std::vector<Eigen::VectorXd> SplineEnergy::shell_changes(const Eigen::VectorXd& v) const {
  const auto n = static_cast<Eigen::Index>(energy_.dimension());
  std::vector<Eigen::VectorXd> change(frames_.count, Eigen::VectorXd::Zero(n));
  for (std::size_t k = 0; k < frames_.count; ++k)
    for (std::size_t i = 0; i < free_[k].size(); ++i)
      change[k][free_[k][i]] = v[offset_[k] + static_cast<Eigen::Index>(i)];
  return change;
}

Eigen::VectorXd SplineEnergy::gather(const std::vector<Eigen::VectorXd>& per_shell) const {
  Eigen::VectorXd out(offset_.back());
  for (std::size_t k = 0; k < frames_.count; ++k)
    for (std::size_t i = 0; i < free_[k].size(); ++i)
      out[offset_[k] + static_cast<Eigen::Index>(i)] = per_shell[k][free_[k][i]];
  return out;
}

Eigen::MatrixXd SplineEnergy::time_operator() const {
  // T = 2 K^3 R^T R + sigma K / 2 D^T D over the free frames, R and D as in the header.
  std::vector<int> position(frames_.count, -1);
  for (std::size_t i = 0; i < free_frames_.size(); ++i)
    position[free_frames_[i]] = static_cast<int>(i);
  const auto m = static_cast<Eigen::Index>(free_frames_.size());
  Eigen::MatrixXd time = Eigen::MatrixXd::Zero(m, m);
  const auto add = [&](const std::vector<std::pair<std::size_t, double>>& stencil, double weight) {
    for (const auto& [i, ci] : stencil)
      for (const auto& [j, cj] : stencil)
        if (position[i] >= 0 && position[j] >= 0)
          time(position[i], position[j]) += weight * ci * cj;
  };
  const double steps = static_cast<double>(frames_.steps());
  for (const auto& term : terms_)
    add({{term->previous, 0.5}, {term->frame, -1.0}, {term->next, 0.5}},
        2.0 * steps * steps * steps);
  if (options_.sigma > 0.0)
    for (std::size_t i = 0; i < frames_.steps(); ++i)
      add({{i, -1.0}, {(i + 1) % frames_.count, 1.0}}, 0.5 * options_.sigma * steps);
  return time;
}

Eigen::VectorXd SplineEnergy::midpoint_preconditioner(const Eigen::VectorXd& r) const {
  const auto shell_of = [&](std::size_t k) -> const Term& {
    return *terms_[static_cast<std::size_t>(term_at_frame_[k])];
  };
  if (time_inverse_.size() == 0) {
    // Block Jacobi: each free shell by its own midpoint Hessian.
    const double steps = static_cast<double>(frames_.steps());
    const double scale = 3.0 * steps * steps * steps;
    std::vector<Eigen::VectorXd> change = shell_changes(r);
    for_each(frames_.count, energy_.dimension(), [&](std::size_t k) {
      if (!free_[k].empty()) change[k] = shell_of(k).solve(change[k]) / scale;
    });
    return gather(change);
  }
  // M = B (T (x) I) B^T with B = blockdiag(P_k^T L_k), A_k = P_k^T L_k L_k^T P_k: solve the
  // lower halves frame by frame, mix the frames by T^{-1}, solve the upper halves.
  const auto m = static_cast<Eigen::Index>(free_frames_.size());
  const auto n = static_cast<Eigen::Index>(free_[free_frames_.front()].size());
  Eigen::MatrixXd halves(n, m);
  for_each(free_frames_.size(), energy_.dimension(), [&](std::size_t i) {
    const std::size_t k = free_frames_[i];
    halves.col(static_cast<Eigen::Index>(i)) =
        shell_of(k).factor.solve_lower(r.segment(offset_[k], n));
  });
  const Eigen::MatrixXd mixed = halves * time_inverse_;
  Eigen::VectorXd z(r.size());
  for_each(free_frames_.size(), energy_.dimension(), [&](std::size_t i) {
    const std::size_t k = free_frames_[i];
    z.segment(offset_[k], n) =
        shell_of(k).factor.solve_upper(mixed.col(static_cast<Eigen::Index>(i)));
  });
  return z;
}

void SplineEnergy::prepare_hessian() {
  for_each(terms_.size(), energy_.dimension(), [&](std::size_t t) {
    Term& term = *terms_[t];
    const Eigen::VectorXd& a = shells_[term.previous];
    const Eigen::VectorXd& b = shells_[term.next];
    energy_.evaluate(shells_[term.frame], term.midpoint, shells::part_hessians,
                     term.at_shell_hessian);
    // Central differences along p_k, a step of 1e-5 of the shell's size.
    const double largest = term.adjoint.size() > 0 ? term.adjoint.cwiseAbs().maxCoeff() : 0.0;
    const double width = largest > 0.0 ? 1e-5 * shell_size(term.midpoint) / largest : 1.0;
    shells::EnergyEvaluation plus, minus;
    const Eigen::VectorXd forward = term.midpoint + width * term.adjoint;
    const Eigen::VectorXd backward = term.midpoint - width * term.adjoint;
    energy_.evaluate(a, forward, shells::part_hessians, plus);
    energy_.evaluate(a, backward, shells::part_hessians, minus);
    difference_quotient(plus, minus, 2.0 * width, term.curvature_before);
    energy_.evaluate(forward, b, shells::part_hessians, plus);
    energy_.evaluate(backward, b, shells::part_hessians, minus);
    difference_quotient(plus, minus, 2.0 * width, term.curvature_after);
    // One pattern (the energy's lower one): the sum entry by entry.
    term.midpoint_block = term.at_shell_hessian.hessian_22;
    double* block = term.midpoint_block.valuePtr();
    const double* before_block = term.curvature_before.hessian_22.valuePtr();
    const double* after_block = term.curvature_after.hessian_11.valuePtr();
    for (Eigen::Index i = 0; i < term.midpoint_block.nonZeros(); ++i)
      block[i] += before_block[i] + after_block[i];
  });
  steps_.resize(options_.sigma > 0.0 ? frames_.steps() : 0);
  for_each(steps_.size(), energy_.dimension(), [&](std::size_t i) {
    energy_.evaluate(shells_[i], shells_[(i + 1) % frames_.count], shells::part_hessians,
                     steps_[i]);
  });
}

Eigen::VectorXd SplineEnergy::hessian_product(const Eigen::VectorXd& v) const {
  const std::vector<Eigen::VectorXd> change = shell_changes(v);
  // Step 1: per term, the midpoint's change and the Lagrangian's Hessian applied to the term's
  // variables (s_{k-1}, s_k, s~_k, s_{k+1}); the midpoint's part goes back through A_k^{-1}.
  struct TermProduct {
    Eigen::VectorXd previous, own, next;  ///< on s_{k-1}, s_k, s_{k+1}
  };
  std::vector<TermProduct> parts(terms_.size());
  for_each(terms_.size(), energy_.dimension(), [&](std::size_t t) {
    const Term& term = *terms_[t];
    const Eigen::VectorXd& da = change[term.previous];
    const Eigen::VectorXd& ds = change[term.frame];
    const Eigen::VectorXd& db = change[term.next];
    const Eigen::VectorXd dm =
        -term.solve(term.before.hessian_12.transpose() * da + term.after.hessian_12 * db);
    const shells::EnergyEvaluation& f = term.at_shell_hessian;
    const shells::EnergyEvaluation& cb = term.curvature_before;
    const shells::EnergyEvaluation& ca = term.curvature_after;
    TermProduct& out = parts[t];
    out.own = symmetric_product(f.hessian_11, ds) + f.hessian_12 * dm;
    Eigen::VectorXd on_midpoint = f.hessian_12.transpose() * ds;
    on_midpoint += symmetric_product(term.midpoint_block, dm);
    out.previous = symmetric_product(cb.hessian_11, da) + cb.hessian_12 * dm;
    on_midpoint += cb.hessian_12.transpose() * da;
    on_midpoint += ca.hessian_12 * db;
    out.next = ca.hessian_12.transpose() * dm;
    out.next += symmetric_product(ca.hessian_22, db);
    // Z^T: the midpoint's part reaches the neighbours through d s~_k / d s_{k-1}, d s_{k+1}.
    const Eigen::VectorXd w = term.solve(on_midpoint);
    out.previous -= term.before.hessian_12 * w;
    out.next -= term.after.hessian_12.transpose() * w;
  });
  // Step 2: summed onto the shells in term order.
  const double steps = static_cast<double>(frames_.steps());
  const double scale = 4.0 * steps * steps * steps;
  const auto n = static_cast<Eigen::Index>(energy_.dimension());
  std::vector<Eigen::VectorXd> product(frames_.count, Eigen::VectorXd::Zero(n));
  for (std::size_t t = 0; t < terms_.size(); ++t) {
    const Term& term = *terms_[t];
    product[term.previous] += scale * parts[t].previous;
    product[term.frame] += scale * parts[t].own;
    product[term.next] += scale * parts[t].next;
  }
  for (std::size_t i = 0; i < steps_.size(); ++i) {
    const std::size_t j = (i + 1) % frames_.count;
    const shells::EnergyEvaluation& e = steps_[i];
    const double weight = options_.sigma * steps;
    product[i] += weight * (symmetric_product(e.hessian_11, change[i]) + e.hessian_12 * change[j]);
    product[j] += weight * (e.hessian_12.transpose() * change[i] +
                            symmetric_product(e.hessian_22, change[j]));
  }
  return gather(product);
}

std::vector<Eigen::VectorXd> SplineEnergy::midpoints() const {
  std::vector<Eigen::VectorXd> out;
  for (const auto& term : terms_) out.push_back(term->midpoint);
  return out;
}

std::vector<double> SplineEnergy::term_energies() const {
  std::vector<double> out;
  for (const auto& term : terms_) out.push_back(term->value);
  return out;
}

double SplineEnergy::path_energy() const {
  const std::size_t step_count = frames_.steps();
  std::vector<double> values(step_count);
  for_each(step_count, energy_.dimension(), [&](std::size_t i) {
    values[i] = energy_.value(shells_[i], shells_[(i + 1) % frames_.count]);
  });
  double sum = 0.0;
  for (const double v : values) sum += v;
  return static_cast<double>(step_count) * sum;
}

}  // namespace shellspline::spline
