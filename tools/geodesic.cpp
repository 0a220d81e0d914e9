// geodesic: the piecewise discrete geodesic through the keyframes of a positions stack.

#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>

#include "cl/runtime.h"
#include "common/error.h"
#include "common/log.h"
#include "common/output_file.h"
#include "common/parallel.h"
#include "geodesic/discrete_geodesic.h"
#include "geodesic/warm_start.h"
#include "mesh/validate.h"
#include "shells/shell_energy.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

namespace {

Eigen::VectorXd as_vector(const std::vector<double>& values) {
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

std::string segment_name(std::int64_t begin, std::int64_t end) {
  return "segment " + std::to_string(begin) + ".." + std::to_string(end);
}

std::string format(const char* pattern, double value) {
  char text[64];
  std::snprintf(text, sizeof text, pattern, value);
  return text;
}

/// The frames of --init by time, checked against the keyframe stack's mesh.
std::map<std::int64_t, Eigen::VectorXd> read_initial_guess(const std::string& path,
                                                           const stack::Header& keys) {
  stack::Reader reader(path);
  reader.require_kind(stack::Kind::positions);
  if (reader.header().faces != keys.faces)
    throw_bad_input(reader.name(), "its mesh differs from the keyframes' mesh");
  std::map<std::int64_t, Eigen::VectorXd> frames;
  stack::Frame frame;
  while (reader.next(frame))
    frames[reader.header().frames[reader.frames_read() - 1].time] = as_vector(frame.positions);
  return frames;
}

}  // namespace

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "geodesic",
      "Piecewise discrete geodesic through the keyframes of a positions stack: between consecutive "
      "keyframes, the minimiser of the path energy K sum W[s_{k-1}, s_k] of the discrete-shells "
      "energy over the frames between them (paper eq. 3), by Newton's method on the whole path. "
      "Writes every frame from the first to the last keyframe time (a period's every frame for a "
      "periodic stack), keyframes flagged.",
      "fstack pack --at 0,10 --fixed base.txt a.ply b.ply | geodesic --eta 1e-3 > path.fs", true};
  std::string input = "-";
  std::string output = "-";
  std::string init_path;
  std::string guess_method = "rotations";
  std::string linear_solver = "auto";
  shells::ParameterOverrides overrides;
  solve::NewtonOptions newton;
  return tool::run(
      spec, argc, argv,
      [&](CLI::App& app) {
        app.add_option("input", input, "keyframe stack, positions (- for stdin)");
        app.add_option("-o,--output", output, "path stack (- for stdout)");
        tool::add_parameter_options(app, overrides);
        app.add_option("--tol", newton.tolerance,
                       "stop at this gradient norm relative to the initial one")
            ->capture_default_str()
            ->check(CLI::PositiveNumber);
        app.add_option("--max-iter", newton.max_iterations, "Newton steps at most per segment")
            ->capture_default_str()
            ->check(CLI::NonNegativeNumber);
        app.add_option("--init", init_path,
                       "initial guess: a positions stack with a frame at every time between "
                       "keyframes (default: see --guess)");
        app.add_option(
               "--linear-solver", linear_solver,
               "Newton's linear solves: 'auto' (direct for one interior frame, else CG), "
               "'direct' (sparse Cholesky of the path Hessian) or 'cg' (conjugate gradients "
               "preconditioned by per-frame Cholesky factors)")
            ->capture_default_str()
            ->check(CLI::IsMember({"auto", "direct", "cg"}));
        app.add_option("--guess", guess_method,
                       "initial guess without --init: 'rotations' (interpolated face rotations and "
                       "stretches) or 'linear' (linear interpolation of positions)")
            ->capture_default_str()
            ->check(CLI::IsMember({"rotations", "linear"}));
      },
      [&](CLI::App&) {
        if (linear_solver == "direct") newton.linear_solver = solve::NewtonLinearSolver::direct;
        if (linear_solver == "cg") newton.linear_solver = solve::NewtonLinearSolver::block_cg;
        // Step 1: the keyframes and the parameters.
        stack::Reader reader(input);
        opencl::Runtime::configure_for_mesh(reader.topology().vertex_count);
        reader.require_kind(stack::Kind::positions);
        stack::Header header = reader.header();
        const shells::ShellParameters parameters = shells::resolve_parameters(overrides, header);
        std::vector<std::int64_t> key_times;
        std::vector<Eigen::VectorXd> keys;
        stack::Frame frame;
        std::size_t ignored = 0;
        while (reader.next(frame)) {
          const stack::FrameTime& time = header.frames[reader.frames_read() - 1];
          if (!time.key) {
            ++ignored;
            continue;
          }
          mesh::check_shell(reader.topology(), frame.positions,
                            reader.name() + ": frame " + std::to_string(reader.frames_read() - 1));
          key_times.push_back(time.time);
          keys.push_back(as_vector(frame.positions));
        }
        if (ignored > 0)
          log::message("ignoring " + std::to_string(ignored) + " frames that are not keyframes");
        const bool periodic = header.period.has_value();
        if (keys.size() < (periodic ? 1u : 2u))
          throw_bad_input(reader.name(), periodic ? "a periodic stack needs at least one keyframe"
                                                  : "needs at least two keyframes");
        if (periodic) {
          key_times.push_back(key_times.front() + *header.period);
          keys.push_back(keys.front());
        }
        std::map<std::int64_t, Eigen::VectorXd> initial;
        if (!init_path.empty()) initial = read_initial_guess(init_path, header);

        // Step 2: one discrete geodesic per segment, the segments in parallel, each on one
        // thread: whole segments use both cores where one segment's assembly and factorizations
        // on a coarse mesh do not (the multiresolution pipeline's coarse level). Messages are
        // printed afterwards, in segment order.
        shells::DiscreteShellsEnergy energy(reader.topology(), parameters,
                                            opencl::Runtime::instance());
        struct Segment {
          std::size_t first_key = 0;        ///< from keys[first_key] to keys[first_key + 1]
          std::int64_t begin = 0, end = 0;  ///< their times
          geodesic::GeodesicSolution solution;
          std::exception_ptr error;
        };
        std::vector<Segment> segments;
        for (std::size_t j = 0; j + 1 < keys.size(); ++j)
          if (key_times[j + 1] - key_times[j] >= 2)
            segments.push_back({j, key_times[j], key_times[j + 1], {}, nullptr});
        std::mutex progress_mutex;
        const auto solve_segment = [&](std::size_t j) {
          Segment& segment = segments[j];
          try {
            const int steps = static_cast<int>(segment.end - segment.begin);
            const Eigen::VectorXd& first = keys[segment.first_key];
            const Eigen::VectorXd& last = keys[segment.first_key + 1];
            std::vector<Eigen::VectorXd> guess;
            if (initial.empty()) {
              guess = guess_method == "linear"
                          ? geodesic::linear_path(first, last, steps)
                          : geodesic::rotation_interpolated_path(reader.topology(), first, last,
                                                                 steps, header.fixed);
            } else {
              for (std::int64_t t = segment.begin + 1; t < segment.end; ++t) {
                const std::int64_t wrapped = periodic ? t % *header.period : t;
                const auto found = initial.find(wrapped);
                if (found == initial.end())
                  throw_bad_input(init_path, "has no frame at time " + std::to_string(wrapped));
                guess.push_back(found->second);
              }
            }
            const std::string name = segment_name(segment.begin, segment.end);
            const auto monitor = [&](int iteration, double value, double gradient, double,
                                     double step) {
              const std::lock_guard<std::mutex> lock(progress_mutex);
              log::progress(name + ": iteration " + std::to_string(iteration) + ", E " +
                            format("%.6g", value) + ", |g| " + format("%.3g", gradient) +
                            ", step " + format("%.3g", step));
            };
            segment.solution = geodesic::discrete_geodesic(energy, first, last, std::move(guess),
                                                           header.fixed, newton, monitor);
          } catch (...) {
            segment.error = std::current_exception();
          }
        };
        // With one thread, no parallel region: inside one (even of one thread) CHOLMOD's own
        // OpenMP loops would start a fresh nested team for every factorization.
        if (segments.size() > 1 && parallel_thread_count() > 1) {
          parallel_for_dynamic(segments.size(), solve_segment);
        } else {
          for (std::size_t j = 0; j < segments.size(); ++j) solve_segment(j);
        }
        log::end_progress();
        for (const Segment& segment : segments)
          if (segment.error) std::rethrow_exception(segment.error);

        std::map<std::int64_t, std::pair<Eigen::VectorXd, bool>> path;
        // A periodic stack's last key is its first again, one period on.
        for (std::size_t j = 0; j + (periodic ? 1 : 0) < keys.size(); ++j)
          path[key_times[j]] = {keys[j], true};
        std::string failure;
        for (Segment& segment : segments) {
          const std::string name = segment_name(segment.begin, segment.end);
          const int steps = static_cast<int>(segment.end - segment.begin);
          const solve::NewtonReport& report = segment.solution.report;
          log::message(name + " (K = " + std::to_string(steps) +
                       "): " + std::to_string(report.iterations) + " Newton iterations (" +
                       std::to_string(report.factorizations) + " factorizations, " +
                       std::to_string(report.cg_iterations) + " CG iterations), E_K " +
                       format("%.10g", segment.solution.path_energy) + ", gradient norm " +
                       format("%.3e", report.gradient_norm) + " (" +
                       format("%.3e", report.gradient_norm /
                                          std::max(report.initial_gradient_norm, 1e-300)) +
                       " of the initial " + format("%.3e", report.initial_gradient_norm) + ")");
          log::message(name + ": seconds in derivatives " +
                       format("%.3f", report.derivative_seconds) + ", factorizations " +
                       format("%.3f", report.factorization_seconds) + ", line search " +
                       format("%.3f", report.line_search_seconds));
          if (!report.converged && failure.empty())
            failure = name + ": not converged (" + report.stop_reason + "): gradient norm " +
                      format("%.3e", report.gradient_norm) + " after " +
                      std::to_string(report.iterations) + " iterations, tolerance " +
                      format("%.1e", newton.tolerance) + " x " +
                      format("%.3e", report.initial_gradient_norm);
          for (int k = 1; k < steps; ++k)
            path[segment.begin + k] = {
                std::move(segment.solution.shells[static_cast<std::size_t>(k)]), false};
        }

        // Step 3: every frame in time order (a periodic stack's times taken modulo the period).
        std::map<std::int64_t, std::pair<Eigen::VectorXd, bool>> ordered;
        for (auto& [time, entry] : path)
          ordered[periodic ? time % *header.period : time] = std::move(entry);
        header.frames.clear();
        for (const auto& [time, entry] : ordered) header.frames.push_back({time, entry.second});
        OutputFile out(output, true);
        stack::Writer writer(out.stream(), header);
        stack::Frame out_frame;
        for (const auto& [time, entry] : ordered) {
          out_frame.positions.assign(entry.first.data(), entry.first.data() + entry.first.size());
          writer.write(out_frame);
        }
        writer.finish();
        out.commit();
        if (!failure.empty()) tool::report_not_converged("", failure);
      });
}
