#include "geodesic/path_energies.h"

#include <cmath>
#include <limits>

#include "geodesic/discrete_geodesic.h"

namespace shellspline::geodesic {
namespace {

constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();

/// Fills step and midpoint from callbacks and sums the totals.
template <typename Step, typename Midpoint>
PathEnergies path_energies(std::size_t frame_count, bool periodic, const Step& step,
                           const Midpoint& midpoint) {
  PathEnergies out;
  out.steps = static_cast<int>(periodic ? frame_count : frame_count - 1);
  out.step.assign(frame_count, not_a_number);
  out.midpoint.assign(frame_count, not_a_number);
  const double k = out.steps;
  double step_sum = 0.0, midpoint_sum = 0.0;
  for (std::size_t i = 0; i < frame_count; ++i) {
    if (i > 0 || periodic) {
      out.step[i] = step((i + frame_count - 1) % frame_count, i);
      step_sum += out.step[i];
    }
    if ((i > 0 && i + 1 < frame_count) || (periodic && frame_count >= 3)) {
      out.midpoint[i] =
          midpoint((i + frame_count - 1) % frame_count, i, (i + 1) % frame_count, out);
      midpoint_sum += out.midpoint[i];
    }
  }
  out.path_energy = k * step_sum;
  out.spline_energy = 4.0 * k * k * k * midpoint_sum;
  return out;
}

}  // namespace

PathEnergies shell_path_energies(const shells::DeformationEnergy& energy,
                                 const std::vector<Eigen::VectorXd>& shells, bool periodic,
                                 const std::vector<std::uint32_t>& fixed_vertices,
                                 const solve::NewtonOptions& options) {
  return path_energies(
      shells.size(), periodic,
      [&](std::size_t a, std::size_t b) { return energy.value(shells[a], shells[b]); },
      [&](std::size_t before, std::size_t k, std::size_t after, PathEnergies& out) {
        MidpointSolver solver(energy, fixed_vertices);
        Eigen::VectorXd midpoint = shells[k];
        const solve::NewtonReport report =
            solver.solve(shells[before], shells[after], midpoint, options);
        out.converged = out.converged && report.converged;
        if (report.initial_gradient_norm > 0.0)
          out.worst_relative_gradient = std::max(
              out.worst_relative_gradient, report.gradient_norm / report.initial_gradient_norm);
        return energy.value(shells[k], midpoint);
      });
}

PathEnergies lta_path_energies(const shells::LtaWeights& weights,
                               const std::vector<shells::Descriptors>& frames, bool periodic) {
  shells::Descriptors average;
  return path_energies(
      frames.size(), periodic,
      [&](std::size_t a, std::size_t b) {
        return shells::lta_energy(weights, frames[a], frames[b]);
      },
      [&](std::size_t before, std::size_t k, std::size_t after, PathEnergies&) {
        const auto mean = [](const std::vector<double>& x, const std::vector<double>& y,
                             std::vector<double>& m) {
          m.resize(x.size());
          for (std::size_t i = 0; i < x.size(); ++i) m[i] = 0.5 * (x[i] + y[i]);
        };
        mean(frames[before].lengths, frames[after].lengths, average.lengths);
        mean(frames[before].angles, frames[after].angles, average.angles);
        mean(frames[before].areas, frames[after].areas, average.areas);
        return shells::lta_energy(weights, frames[k], average);
      });
}

}  // namespace shellspline::geodesic
