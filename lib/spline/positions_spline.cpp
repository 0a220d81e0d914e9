#include "spline/positions_spline.h"

#include <cstdio>
#include <map>

#include "common/error.h"

namespace shellspline::spline {
namespace {

std::string scientific(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3e", value);
  return text;
}

/// The frames of the --init stack at the grid's free times, checked against the keys' mesh.
void read_initial_guess(const std::string& path, const PositionsSplineInput& input,
                        std::vector<Eigen::VectorXd>& shells) {
  stack::Reader reader(path);
  reader.require_kind(stack::Kind::positions);
  if (reader.header().faces != input.header.faces)
    throw_bad_input(reader.name(), "its mesh differs from the keyframes' mesh");
  std::map<std::int64_t, std::size_t> frame_at;
  for (std::size_t k = 0; k < input.frames.count; ++k)
    if (!input.frames.held[k]) frame_at[input.first_time + static_cast<std::int64_t>(k)] = k;
  std::vector<char> found(input.frames.count, 0);
  stack::Frame frame;
  while (reader.next(frame)) {
    const auto slot = frame_at.find(reader.header().frames[reader.frames_read() - 1].time);
    if (slot == frame_at.end()) continue;
    shells[slot->second] = Eigen::Map<const Eigen::VectorXd>(
        frame.positions.data(), static_cast<Eigen::Index>(frame.positions.size()));
    found[slot->second] = 1;
  }
  for (const auto& [time, k] : frame_at)
    if (!found[k]) throw_bad_input(reader.name(), "has no frame at time " + std::to_string(time));
}

}  // namespace

PositionsSplineSummary solve_positions_spline(const shells::DeformationEnergy& energy,
                                              const mesh::Topology& topology,
                                              const PositionsSplineInput& input,
                                              const PositionsSplineOptions& options,
                                              OutputStream& output) {
  const SplineFrames& frames = input.frames;
  PositionsSplineSummary summary;
  // Step 1: the shells of every frame: the keyframes, and the initial guess between them.
  std::vector<Eigen::VectorXd> shells(frames.count);
  std::size_t next_key = 0;
  for (std::size_t k = 0; k < frames.count; ++k)
    if (frames.held[k]) shells[k] = input.keys.at(next_key++);
  for (std::size_t k = 0; k < frames.count; ++k)
    if (!frames.held[k]) {
      // A placeholder until the initial guess: the previous frame's shell.
      std::size_t from = k;
      while (!frames.held[from]) from = (from + frames.count - 1) % frames.count;
      shells[k] = shells[from];
    }
  if (options.init.empty())
    summary.segments = piecewise_geodesic(energy, &topology, frames, shells, input.header.fixed,
                                          options.geodesic, options.segment_monitor);
  else
    read_initial_guess(options.init, input, shells);
  const std::vector<Eigen::VectorXd> keys_in = shells;

  // Step 2: the spline.
  summary.report =
      minimize_spline(energy, frames, shells, input.header.fixed, options.spline, options.monitor);
  const solve::GradientReport& report = summary.report.optimizer;
  summary.converged = report.converged;
  if (!report.converged)
    summary.failure =
        "not converged (" + report.stop_reason + ") after " + std::to_string(report.iterations) +
        " iterations: gradient norm " + scientific(report.gradient_norm) + ", " +
        scientific(report.gradient_norm / std::max(report.initial_gradient_norm, 1e-300)) +
        " of the initial " + scientific(report.initial_gradient_norm) + " (tolerance " +
        scientific(options.spline.gradient.tolerance) + ")";

  // Step 3: every grid frame, keyframes flagged and copied unchanged.
  stack::Header header = input.header;
  header.frames.clear();
  for (std::size_t k = 0; k < frames.count; ++k)
    header.frames.push_back({input.first_time + static_cast<std::int64_t>(k), frames.held[k] != 0});
  header.period = frames.periodic
                      ? std::optional<std::int64_t>(static_cast<std::int64_t>(frames.count))
                      : std::nullopt;
  header.set_param("sigma", options.spline.energy.sigma);
  stack::Writer writer(output, header);
  stack::Frame frame;
  for (std::size_t k = 0; k < frames.count; ++k) {
    const Eigen::VectorXd& shell = frames.held[k] ? keys_in[k] : shells[k];
    frame.positions.assign(shell.data(), shell.data() + shell.size());
    writer.write(frame);
  }
  writer.finish();
  return summary;
}

}  // namespace shellspline::spline
