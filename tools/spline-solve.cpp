// spline-solve: the spline through the keyframes of a stack. On a positions stack it is the
// nonlinear spline in shell space (sections 5-6); on an lta stack (from lta-encode) the LΘA
// spline of section 7: one small linear system per descriptor.

#include <cstdio>
#include <sstream>

#include "cl/runtime.h"
#include "common/error.h"
#include "common/log.h"
#include "common/output_file.h"
#include "lta/spline_solve.h"
#include "mesh/validate.h"
#include "shells/shell_energy.h"
#include "shells/shell_parameters.h"
#include "spline/positions_spline.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

namespace {

std::string times_text(const std::vector<std::int64_t>& times) {
  std::ostringstream text;
  const std::size_t shown = std::min<std::size_t>(times.size(), 12);
  for (std::size_t i = 0; i < shown; ++i) text << (i ? ", " : "") << times[i];
  if (shown < times.size()) text << ", ... (" << times.size() << " frames)";
  return text.str();
}

void report(const lta::SplineSolveSummary& summary) {
  if (summary.skipped_frames > 0)
    log::message("ignored " + std::to_string(summary.skipped_frames) +
                 " non-key frames of the input");
  log::message(lta::to_string(summary.boundary) + " spline: " + std::to_string(summary.frames) +
               " frames through " + std::to_string(summary.keyframes) + " keyframes");
  if (summary.nonpositive_lengths + summary.nonpositive_areas > 0)
    log::message(
        std::to_string(summary.nonpositive_lengths) + " edge lengths and " +
        std::to_string(summary.nonpositive_areas) + " triangle areas came out <= 0, in frames " +
        times_text(summary.frames_with_nonpositive) + "; lta-reconstruct gives them weight 0");
}

std::string format(const char* pattern, double value) {
  char text[64];
  std::snprintf(text, sizeof text, pattern, value);
  return text;
}

/// The options only the nonlinear spline (positions stacks) takes.
struct NonlinearArguments {
  shells::ParameterOverrides overrides;
  spline::PositionsSplineOptions options;
  std::string optimizer = "newton";
};

/// The nonlinear spline through the keyframes of `reader` (a positions stack), written to
/// `output`; exit 4 (result written) when it does not converge.
void solve_nonlinear(stack::Reader& reader, NonlinearArguments& arguments,
                     std::optional<lta::BoundaryCondition> boundary,
                     std::optional<std::int64_t> period, const std::string& output) {
  // Step 1: the keyframes, the parameters and the time grid.
  spline::PositionsSplineInput input;
  input.header = reader.header();
  const shells::ShellParameters parameters =
      shells::resolve_parameters(arguments.overrides, input.header);
  std::vector<std::int64_t> key_times;
  stack::Frame frame;
  std::size_t ignored = 0;
  while (reader.next(frame)) {
    const stack::FrameTime& time = input.header.frames[reader.frames_read() - 1];
    if (!time.key) {
      ++ignored;
      continue;
    }
    mesh::check_shell(reader.topology(), frame.positions,
                      reader.name() + ": frame " + std::to_string(reader.frames_read() - 1));
    key_times.push_back(time.time);
    input.keys.push_back(Eigen::Map<const Eigen::VectorXd>(
        frame.positions.data(), static_cast<Eigen::Index>(frame.positions.size())));
  }
  if (ignored > 0)
    log::message("ignored " + std::to_string(ignored) + " non-key frames of the input");
  const lta::BoundaryCondition condition = boundary.value_or(
      input.header.period ? lta::BoundaryCondition::periodic : lta::BoundaryCondition::natural);
  const lta::SplineGrid grid =
      lta::make_spline_grid(key_times, condition, period ? period : input.header.period);
  input.first_time = grid.first_time;
  input.frames.count = grid.frame_count;
  input.frames.periodic = grid.periodic();
  input.frames.held.assign(grid.is_key.begin(), grid.is_key.end());

  // Step 2: the spline, from the piecewise geodesic or --init.
  spline::PositionsSplineOptions& options = arguments.options;
  options.spline.optimizer = spline::parse_optimizer(arguments.optimizer);
  options.segment_monitor = [&](const spline::GeodesicSegment& segment) {
    log::message("piecewise geodesic, frames " + std::to_string(segment.first) + ".." +
                 std::to_string(segment.last) + ": " + std::to_string(segment.report.iterations) +
                 " Newton iterations, E " + format("%.10g", segment.path_energy) +
                 (segment.report.converged ? "" : " (not converged)"));
  };
  options.monitor = [](int iteration, double value, double gradient) {
    log::progress("iteration " + std::to_string(iteration) + ": F " + format("%.10g", value) +
                  ", |g| " + format("%.3e", gradient));
  };
  const shells::DiscreteShellsEnergy energy(reader.topology(), parameters,
                                            opencl::Runtime::instance());
  OutputFile out(output, true);
  const spline::PositionsSplineSummary summary =
      spline::solve_positions_spline(energy, reader.topology(), input, options, out.stream());
  out.commit();
  log::end_progress();

  // Step 3: the report.
  const spline::SplineReport& report = summary.report;
  log::message(
      lta::to_string(condition) + " nonlinear spline: " + std::to_string(grid.frame_count) +
      " frames through " + std::to_string(grid.key_frames.size()) + " keyframes, " +
      spline::to_string(options.spline.optimizer) + " " +
      std::to_string(report.optimizer.iterations) + " iterations, F " +
      format("%.10g", report.initial_spline_energy) + " -> " +
      format("%.10g", report.spline_energy) + ", E " + format("%.10g", report.path_energy) +
      ", gradient norm " + format("%.3e", report.optimizer.gradient_norm) + ", " +
      format("%.2f", report.seconds) + " s");
  if (!summary.converged) tool::report_not_converged("spline", summary.failure);
}

}  // namespace

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "spline-solve",
      "Solve the spline through the keyframes of a stack: every frame from the first to the last "
      "keyframe (periodic: 0..P-1), keyframes copied unchanged. On a positions stack this is the "
      "nonlinear spline in the space of discrete shells (paper, sections 5-6: F_K = 4K^3 sum "
      "W[s_k, s~_k] with geodesic midpoints s~_k, started from the piecewise geodesic or --init); "
      "on LΘA descriptors (an lta stack from lta-encode) the linear LΘA spline of section 7.",
      "fstack generate ellipsoids | spline-solve --eta 0.1 > spline.fs\n"
      "  fstack generate bar | lta-encode | spline-solve | lta-reconstruct > spline.fs",
      true};
  std::string input = "-";
  std::string output = "-";
  std::string boundary;
  std::optional<std::int64_t> period;
  shells::ParameterOverrides overrides;
  std::string reference = "first";
  NonlinearArguments nonlinear;
  solve::GradientOptions& gradient = nonlinear.options.spline.gradient;
  double& sigma = nonlinear.options.spline.energy.sigma;
  return tool::run(
      spec, argc, argv,
      [&](CLI::App& app) {
        app.add_option("input", input, "keyframe stack (- for stdin)");
        app.add_option("-o,--output", output, "spline stack (- for stdout)");
        app.add_option("--bc", boundary,
                       "boundary conditions: natural, periodic or hermite (default: periodic when "
                       "the stack has a period, else natural); hermite keeps the shells at the "
                       "first two and last two frames, which must be keyframes")
            ->check(CLI::IsMember({"natural", "periodic", "hermite"}));
        app.add_option("--period", period,
                       "period P of a periodic spline (frames 0..P-1; default: the stack's)")
            ->check(CLI::PositiveNumber);
        tool::add_parameter_options(app, overrides);
        app.add_option("--sigma", sigma, "positions: weight of the path energy E_K added to F_K")
            ->capture_default_str()
            ->check(CLI::NonNegativeNumber);
        app.add_option("--tol", gradient.tolerance,
                       "positions: stop at this gradient norm relative to the initial one")
            ->capture_default_str()
            ->check(CLI::PositiveNumber);
        app.add_option("--max-iter", gradient.max_iterations, "positions: iterations at most")
            ->capture_default_str()
            ->check(CLI::NonNegativeNumber);
        app.add_option("--optimizer", nonlinear.optimizer,
                       "positions: 'newton' (truncated Newton with the exact Hessian), 'lbfgs', "
                       "or 'gradient-descent' (the paper's, with step-size control)")
            ->capture_default_str()
            ->check(CLI::IsMember({"newton", "lbfgs", "gradient-descent"}));
        app.add_option("--init", nonlinear.options.init,
                       "positions: initial guess, a positions stack with a frame at every time "
                       "that is not a keyframe (e.g. the LΘA spline; default: the piecewise "
                       "geodesic)");
        app.add_option("--reference", reference,
                       "reference shells of the LΘA energy: 'first' (the first keyframe, constant) "
                       "or a positions stack with one shell per output frame (e.g. from geodesic); "
                       "recorded in the header (the keyframe's time, the shells' hashes by time) "
                       "for lta-reconstruct");
      },
      [&](CLI::App& app) {
        stack::Reader reader(input);
        opencl::Runtime::configure_for_mesh(reader.topology().vertex_count);
        std::optional<lta::BoundaryCondition> condition;
        if (!boundary.empty()) condition = lta::parse_boundary_condition(boundary);
        if (reader.header().kind == stack::Kind::positions) {
          if (reference != "first")
            throw Error(ExitCode::usage, "--reference", "only LΘA (lta) stacks take it");
          nonlinear.overrides = overrides;
          solve_nonlinear(reader, nonlinear, condition, period, output);
          return;
        }
        for (const char* option : {"--sigma", "--tol", "--max-iter", "--optimizer", "--init"})
          if (app.count(option) > 0)
            throw Error(ExitCode::usage, option,
                        "only positions stacks (the nonlinear spline) take it");
        lta::SplineSolveOptions options;
        options.boundary = condition;
        options.period = period;
        options.reference = reference;
        options.parameters =
            lta::resolve_parameters(reader.header(), overrides.mu, overrides.lambda, overrides.eta);
        OutputFile out(output, true);
        const lta::SplineSolveSummary summary =
            lta::solve_lta_spline(reader, options, out.stream());
        out.commit();
        report(summary);
      });
}
