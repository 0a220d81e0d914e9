// spline-solve: the spline through the keyframes of a stack. On an lta stack (from lta-encode)
// it is the LΘA spline of section 7: one small linear system per descriptor.

#include <sstream>

#include "common/error.h"
#include "common/log.h"
#include "common/output_file.h"
#include "lta/spline_solve.h"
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

}  // namespace

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "spline-solve",
      "Solve the spline through the keyframes of a stack. On LΘA descriptors (an lta stack from "
      "lta-encode) this is the linear LΘA spline of the paper's section 7: every frame from the "
      "first to the last keyframe (periodic: 0..P-1), keyframes copied unchanged.",
      "fstack generate bar | lta-encode | spline-solve | lta-reconstruct > spline.fs", true};
  std::string input = "-";
  std::string output = "-";
  std::string boundary;
  std::optional<std::int64_t> period;
  std::optional<double> mu, lambda, eta;
  std::string reference = "first";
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
        app.add_option("--mu", mu, "length weight (default: the stack's, else 1)");
        app.add_option("--lambda", lambda, "area weight (default: the stack's, else 1)");
        app.add_option("--eta", eta, "bending weight (default: the stack's, else 1e-3)");
        app.add_option("--reference", reference,
                       "reference shells of the LΘA energy: 'first' (the first keyframe, constant) "
                       "or a positions stack with one shell per output frame (e.g. from geodesic); "
                       "recorded in the header (the keyframe's time, the shells' hashes by time) "
                       "for lta-reconstruct");
      },
      [&](CLI::App&) {
        stack::Reader reader(input);
        if (reader.header().kind == stack::Kind::positions)
          throw Error(ExitCode::bad_input, reader.name(),
                      "a positions stack: the nonlinear spline is not available yet; encode the "
                      "keyframes first (lta-encode) for the LΘA spline");
        lta::SplineSolveOptions options;
        if (!boundary.empty()) options.boundary = lta::parse_boundary_condition(boundary);
        options.period = period;
        options.reference = reference;
        options.parameters = lta::resolve_parameters(reader.header(), mu, lambda, eta);
        OutputFile out(output, true);
        const lta::SplineSolveSummary summary =
            lta::solve_lta_spline(reader, options, out.stream());
        out.commit();
        report(summary);
      });
}
