// lta-reconstruct: shells from LΘA descriptors (paper, eq. 12), frame by frame in parallel.

#include <cstdio>
#include <sstream>

#include "cl/runtime.h"
#include "common/log.h"
#include "common/output_file.h"
#include "lta/reconstruct_stack.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

namespace {

/// `value` to `digits` significant digits (a trace's energies take six: a tail step changes
/// the energy in its fourth).
std::string scientific(double value, int digits = 3) {
  char text[32];
  std::snprintf(text, sizeof text, "%.*g", digits, value);
  return text;
}

const char* start_name(lta::StartShell start) {
  switch (start) {
    case lta::StartShell::init:
      return "init";
    case lta::StartShell::corrected_init:
      return "corrected init";
    case lta::StartShell::nearest:
      return "nearest";
    case lta::StartShell::linear:
      return "linear";
    case lta::StartShell::quadratic:
      return "quadratic";
    case lta::StartShell::cubic:
      return "cubic";
  }
  return "";
}

const char* outcome_name(solve::GaussNewtonStep::Outcome outcome) {
  switch (outcome) {
    case solve::GaussNewtonStep::Outcome::accepted:
      return "accepted";
    case solve::GaussNewtonStep::Outcome::backtracked:
      return "backtracked";
    case solve::GaussNewtonStep::Outcome::rejected:
      return "rejected";
    case solve::GaussNewtonStep::Outcome::stalled:
      return "stalled";
  }
  return "";
}

/// One line per tried Gauss-Newton step (--trace).
void trace(std::int64_t time, const lta::ReconstructionStep& told) {
  const solve::GaussNewtonStep& s = told.step;
  log::message("frame " + std::to_string(time) + " step " + std::to_string(s.iteration) +
               ": damping " + scientific(s.damping) + ", " + std::to_string(told.cg_iterations) +
               " CG, " + std::to_string(told.factorizations) + " factorizations, reach " +
               scientific(s.reach) + ", step " + scientific(s.step) + " x tol, energy " +
               scientific(s.energy, 6) + " -> " + scientific(s.new_energy, 6) + " (gain " +
               scientific(s.gain) + "), " + outcome_name(s.outcome) + ", " +
               std::to_string(static_cast<long>(1000.0 * told.seconds)) + " ms");
}

void report(const lta::ReconstructStackSummary& summary, bool with_init) {
  std::vector<std::int64_t> failed;
  int iterations = 0, cg = 0, init_starts = 0, solved = 0;
  int factorizations = static_cast<int>(summary.keyframe_factorizations);
  double solve_seconds = 0.0;
  for (const lta::FrameOutcome& frame : summary.frames) {
    if (frame.copied) continue;
    const lta::FrameSolveReport& r = frame.report;
    iterations += r.iterations;
    cg += r.cg_iterations;
    factorizations += r.factorizations;
    solve_seconds += r.seconds;
    ++solved;
    if (frame.start == lta::StartShell::init || frame.start == lta::StartShell::corrected_init)
      ++init_starts;
    std::string line = "frame " + std::to_string(frame.time) + " (from " + start_name(frame.start) +
                       "): " + std::to_string(r.iterations) + " Gauss-Newton steps (" +
                       std::to_string(r.cg_iterations) + " CG, " +
                       std::to_string(r.factorizations) + " factorizations), energy " +
                       scientific(r.initial_energy) + " -> " + scientific(r.final_energy) + ", " +
                       std::to_string(static_cast<int>(1000 * r.seconds)) + " ms";
    if (!r.converged) line += ", NOT CONVERGED";
    if (frame.degenerate_faces > 0)
      line += ", " + std::to_string(frame.degenerate_faces) + " degenerate faces";
    if (frame.flipped_faces > 0)
      line += ", " + std::to_string(frame.flipped_faces) + " flipped faces";
    log::message(line);
    if (!r.converged) failed.push_back(frame.time);
  }
  log::message(
      "reconstructed " + std::to_string(summary.frames.size()) + " frames in " +
      scientific(summary.seconds) + " s on " + std::to_string(summary.threads) +
      " threads: " + std::to_string(iterations) + " Gauss-Newton steps, " + std::to_string(cg) +
      " CG iterations, " + std::to_string(factorizations) + " factorizations (" +
      std::to_string(summary.keyframe_factorizations) + " at keyframes)" +
      (iterations > 0 ? ", " + scientific(1000 * solve_seconds / iterations) + " ms per step"
                      : "") +
      (with_init ? ", " + std::to_string(init_starts) + " of " + std::to_string(solved) +
                       " solved frames from their --init shells"
                 : ""));
  if (!failed.empty()) {
    std::ostringstream frames;
    for (std::size_t i = 0; i < failed.size(); ++i) frames << (i ? ", " : "") << failed[i];
    tool::report_not_converged("", std::to_string(failed.size()) + " frames did not converge: " +
                                       frames.str() + " (their best shells are in the output)");
  }
}

}  // namespace

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "lta-reconstruct",
      "Reconstruct shells from LΘA descriptors (an lta stack, e.g. from spline-solve): per frame, "
      "Gauss-Newton on the LΘA energy with the spline's reference weights and parameters; "
      "keyframes with positions come back exactly, the other frames start from their neighbour "
      "towards the nearest keyframe.",
      "fstack generate bar | lta-encode | spline-solve | lta-reconstruct > spline.fs", true};
  std::string input = "-";
  std::string output = "-";
  shells::ParameterOverrides overrides;
  std::string solver = "rotated-pcg";
  std::string init_role = "start";
  lta::ReconstructStackOptions options;
  bool trace_steps = false;
  return tool::run(
      spec, argc, argv,
      [&](CLI::App& app) {
        app.add_option("input", input, "descriptor stack (- for stdin)");
        app.add_option("-o,--output", output, "positions stack (- for stdout)");
        app.add_option(
            "--reference", options.reference,
            "a per-frame reference: the reference shells spline-solve was given (positions "
            "stack, one shell per frame, each checked against the spline's record); a constant "
            "reference: an lta stack that holds its keyframe (e.g. the unsplit spline, for a "
            "piece that lacks it); default: the stack's own constant reference");
        CLI::Option* init_option = app.add_option(
            "--init", options.init, "initial guesses (positions stack, one shell per frame)");
        app.add_option("--init-as", init_role,
                       "start: every frame starts from its --init shell, on its own; candidate: "
                       "frames march from the keyframes and the --init shell competes with the "
                       "extrapolations (lowest energy wins)")
            ->capture_default_str()
            ->check(CLI::IsMember({"start", "candidate"}))
            ->needs(init_option);
        tool::add_parameter_options(app, overrides);
        app.add_option("--tol", options.solver.tolerance,
                       "converged when a step moves no vertex coordinate more than this times the "
                       "bounding-box diagonal")
            ->capture_default_str()
            ->check(CLI::PositiveNumber);
        app.add_option("--max-iter", options.solver.max_iterations, "Gauss-Newton steps per frame")
            ->capture_default_str()
            ->check(CLI::PositiveNumber);
        app.add_option(
               "--linear-solver", solver,
               "direct (factorize every step), pcg (CG preconditioned by a reused factorization) "
               "or rotated-pcg (that factorization rotated onto each shell)")
            ->capture_default_str()
            ->check(CLI::IsMember({"direct", "pcg", "rotated-pcg"}));
        app.add_option(
               "--extrapolate", options.extrapolation,
               "highest order of the polynomial through the nearest solved frames that gives a "
               "frame's initial guess (0: the nearest itself, 1, 2, 3)")
            ->capture_default_str()
            ->check(CLI::Range(0, 3));
        app.add_option("--cg-tol", options.solver.cg_tolerance,
                       "relative residual of each step's CG solve")
            ->capture_default_str();
        app.add_option("--frames-at-once", options.frames_at_once,
                       "frames solved at once (default: one per core); the cores left over "
                       "split the preconditioner solves of a large mesh, and fewer frames at "
                       "once hold fewer factors in memory")
            ->check(CLI::PositiveNumber);
        app.add_flag("--trace", trace_steps,
                     "one line on stderr per tried Gauss-Newton step: damping, CG iterations, "
                     "factorizations, the fraction before a flip, step length, energies, time");
        app.add_flag("!--double-preconditioner", options.solver.single_precision_preconditioner,
                     "keep preconditioner factors in double precision (default: single)");
      },
      [&](CLI::App&) {
        stack::Reader reader(input);
        opencl::Runtime::configure_for_mesh(reader.topology().vertex_count);
        options.solver.parameters =
            lta::resolve_parameters(reader.header(), overrides.mu, overrides.lambda, overrides.eta);
        options.solver.linear_solver = lta::parse_linear_solver(solver);
        options.init_as_candidate = init_role == "candidate";
        options.solver.use_opencl = opencl::Runtime::instance().uses_opencl();
        if (trace_steps)
          options.on_step = [&](std::size_t frame, const lta::ReconstructionStep& told) {
            trace(reader.header().frames[frame].time, told);
          };
        OutputFile out(output, true);
        const lta::ReconstructStackSummary summary =
            lta::reconstruct_lta_stack(reader, options, out.stream());
        out.commit();
        report(summary, !options.init.empty());
      });
}
