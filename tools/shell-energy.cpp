// shell-energy: per-frame energies of a path (Figs. 11, 12) as a tab-separated table.

#include <cmath>
#include <cstdio>

#include "cl/runtime.h"
#include "common/error.h"
#include "common/log.h"
#include "common/output_file.h"
#include "geodesic/path_energies.h"
#include "shells/lta_energy.h"
#include "shells/shell_energy.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

namespace {

std::string number(double value) {
  if (std::isnan(value)) return "nan";
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "shell-energy",
      "Energies along a path, one row per frame, tab-separated with a header line: k, time, key, "
      "W[s_{k-1}, s_k], the spline term W[s_k, s~_k] (s~_k the geodesic midpoint of the "
      "neighbours, solved), and the running sums whose last row gives E_K = K sum W[s_{k-1}, s_k] "
      "and F_K = 4 K^3 sum W[s_k, s~_k]. For an LΘA stack: the quadratic LΘA energy with the first "
      "keyframe as reference, midpoints the averages of the neighbours.",
      "geodesic keys.fs | shell-energy > energy.tsv", true};
  std::string input = "-";
  std::string output = "-";
  shells::ParameterOverrides overrides;
  solve::NewtonOptions newton;
  // Relative to the forces that balance at the midpoint; tighter stalls at the rounding floor
  // of large meshes (about 2e-10 for the 5k-vertex cactus), and W's error is quadratic in it.
  newton.tolerance = 1e-8;
  return tool::run(
      spec, argc, argv,
      [&](CLI::App& app) {
        app.add_option("input", input, "path stack with a frame at every time (- for stdin)");
        app.add_option("-o,--output", output, "table (- for stdout)");
        tool::add_parameter_options(app, overrides);
        app.add_option("--tol", newton.tolerance,
                       "midpoint solves: relative gradient norm to reach")
            ->capture_default_str()
            ->check(CLI::PositiveNumber);
        app.add_option("--max-iter", newton.max_iterations, "midpoint solves: Newton steps at most")
            ->capture_default_str()
            ->check(CLI::NonNegativeNumber);
      },
      [&](CLI::App&) {
        // Step 1: the whole path (consecutive times; a periodic stack every time of its period).
        stack::Reader reader(input);
        opencl::Runtime::configure_for_mesh(reader.topology().vertex_count);
        stack::Header header = reader.header();
        const shells::ShellParameters parameters = shells::resolve_parameters(overrides, header);
        const std::vector<stack::Frame> frames = stack::read_all_frames(reader);
        if (frames.size() < 2) throw_bad_input(reader.name(), "needs at least two frames");
        for (std::size_t i = 1; i < frames.size(); ++i)
          if (header.frames[i].time != header.frames[i - 1].time + 1)
            throw_bad_input(reader.name(), "frame " + std::to_string(i) + " (time " +
                                               std::to_string(header.frames[i].time) +
                                               ") does not follow the previous frame's time");
        const bool periodic = header.period.has_value();
        if (periodic &&
            (header.frames.front().time != 0 || header.frames.back().time + 1 != *header.period))
          throw_bad_input(reader.name(),
                          "a periodic path needs a frame at every time of its period");

        // Step 2: the energies.
        geodesic::PathEnergies energies;
        if (header.kind == stack::Kind::lta) {
          std::vector<shells::Descriptors> descriptors(frames.size());
          std::size_t reference = 0;
          for (std::size_t i = 0; i < frames.size(); ++i) {
            descriptors[i] = {frames[i].lengths, frames[i].angles, frames[i].areas};
            if (header.frames[i].key && !header.frames[reference].key) reference = i;
          }
          const shells::LtaWeights weights =
              shells::lta_weights(reader.topology(), descriptors[reference], parameters);
          energies = geodesic::lta_path_energies(weights, descriptors, periodic);
        } else {
          std::vector<Eigen::VectorXd> shells;
          for (const stack::Frame& frame : frames)
            shells.push_back(Eigen::Map<const Eigen::VectorXd>(
                frame.positions.data(), static_cast<Eigen::Index>(frame.positions.size())));
          const shells::DiscreteShellsEnergy energy(reader.topology(), parameters,
                                                    opencl::Runtime::instance());
          energies = geodesic::shell_path_energies(energy, shells, periodic, header.fixed, newton);
        }

        // Step 3: the table.
        OutputFile out(output, false);
        std::string table = "k\ttime\tkey\tW_step\tW_midpoint\tE_sum\tF_sum\n";
        const double k3 = 4.0 * std::pow(energies.steps, 3);
        double step_sum = 0.0, midpoint_sum = 0.0;
        for (std::size_t i = 0; i < frames.size(); ++i) {
          if (!std::isnan(energies.step[i])) step_sum += energies.step[i];
          if (!std::isnan(energies.midpoint[i])) midpoint_sum += energies.midpoint[i];
          table += std::to_string(i) + "\t" + std::to_string(header.frames[i].time) + "\t" +
                   (header.frames[i].key ? "1" : "0") + "\t" + number(energies.step[i]) + "\t" +
                   number(energies.midpoint[i]) + "\t" + number(energies.steps * step_sum) + "\t" +
                   number(k3 * midpoint_sum) + "\n";
        }
        out.stream().write(table);
        out.commit();
        log::message("E_K " + number(energies.path_energy) + ", F_K " +
                     number(energies.spline_energy) + " (K = " + std::to_string(energies.steps) +
                     ")");
        if (!energies.converged)
          tool::report_not_converged(
              "midpoints", "a midpoint solve did not converge (worst relative gradient norm " +
                               number(energies.worst_relative_gradient) + ")");
      });
}
