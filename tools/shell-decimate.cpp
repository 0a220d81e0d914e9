// shell-decimate: simultaneous decimation of every shell of a stack (paper, section 8).

#include <cmath>

#include "cl/runtime.h"
#include "common/error.h"
#include "common/log.h"
#include "common/output_file.h"
#include "mesh/topology.h"
#include "mesh/validate.h"
#include "multires/decimate.h"
#include "multires/hierarchy.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

namespace {

/// The reader's limit on one header line; a longer hierarchy must go to a file.
constexpr std::size_t max_header_line = (std::size_t{1} << 20) - 1;

}  // namespace

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "shell-decimate",
      "Decimate every shell of a positions stack with one sequence of halfedge collapses, "
      "ordered by the sum over the shells of the quadric error. The coarse vertices are a subset "
      "of the fine ones; the coarse-to-fine relation goes into the header (and --hierarchy).",
      "shell-decimate --fraction 0.05 keys.fs > coarse-keys.fs", true};
  std::string input = "-";
  std::string output = "-";
  std::string hierarchy_path;
  std::size_t vertices = 0;
  double fraction = 0;
  double max_normal_change_degrees = 60;
  multires::DecimationOptions options;
  return tool::run(
      spec, argc, argv,
      [&](CLI::App& app) {
        app.add_option("input", input, "positions stack (- for stdin)");
        app.add_option("-o,--output", output, "coarse positions stack (- for stdout)");
        CLI::Option* vertices_option =
            app.add_option("--vertices", vertices, "vertices to keep")->check(CLI::PositiveNumber);
        CLI::Option* fraction_option =
            app.add_option("--fraction", fraction, "fraction of the vertices to keep, in (0, 1]")
                ->check(CLI::Range(0.0, 1.0));
        vertices_option->excludes(fraction_option);
        fraction_option->excludes(vertices_option);
        app.add_option("--hierarchy", hierarchy_path,
                       "also write the coarse-to-fine relation to this file (for prolongate "
                       "--hierarchy)");
        app.add_flag("--keep-fixed", options.keep_fixed,
                     "never remove a fixed vertex (default: fixed vertices may collapse into "
                     "fixed neighbours)");
        app.add_option("--max-normal-change", max_normal_change_degrees,
                       "refuse collapses that turn a face normal by more than this many degrees "
                       "in any shell")
            ->check(CLI::Range(0.0, 180.0))
            ->capture_default_str();
        app.add_option("--min-quality", options.min_quality,
                       "refuse collapses that leave a face of lower quality (4 sqrt(3) area / "
                       "sum of squared sides) in any shell, unless it was worse before")
            ->check(CLI::Range(0.0, 1.0))
            ->capture_default_str();
      },
      [&](CLI::App& app) {
        if (app.count("--vertices") + app.count("--fraction") == 0)
          throw Error(ExitCode::usage, "usage", "give --vertices N or --fraction G (see --help)");
        if (app.count("--fraction") && !(fraction > 0))
          throw Error(ExitCode::usage, "--fraction", "must be greater than 0");

        // Step 1: every shell of the input, validated.
        stack::Reader reader(input);
        opencl::Runtime::configure_for_mesh(reader.topology().vertex_count);
        reader.require_kind(stack::Kind::positions);
        const mesh::Topology& topology = reader.topology();
        std::vector<std::vector<double>> poses;
        stack::Frame frame;
        while (reader.next(frame)) {
          mesh::check_shell(topology, frame.positions,
                            reader.name() + ": frame " + std::to_string(reader.frames_read() - 1));
          poses.push_back(std::move(frame.positions));
        }
        if (poses.empty()) throw_bad_input(reader.name(), "the stack has no frames");

        // Step 2: decimate all shells at once.
        const std::size_t fine_count = topology.vertex_count;
        options.target_vertices =
            app.count("--vertices")
                ? vertices
                : std::max<std::size_t>(
                      1, static_cast<std::size_t>(std::llround(fraction * double(fine_count))));
        options.max_normal_change = max_normal_change_degrees * M_PI / 180.0;
        opencl::Runtime& runtime = opencl::Runtime::instance();
        options.use_opencl = runtime.uses_opencl();
        const multires::Decimation coarse =
            multires::decimate(topology, poses, reader.header().fixed, options, runtime);

        // Step 3: the coarse header, with the hierarchy line appended to the metadata.
        stack::Header header = reader.header();
        header.vertex_count = coarse.kept.size();
        header.faces = coarse.faces;
        header.edge_count =
            mesh::build_topology(header.vertex_count, header.faces, "coarse mesh").edge_count();
        header.fixed = coarse.fixed;
        multires::Hierarchy hierarchy;
        hierarchy.fine_vertex_count = fine_count;
        hierarchy.fine_connectivity = multires::connectivity_checksum(topology.faces);
        hierarchy.coarse_connectivity = multires::connectivity_checksum(coarse.faces);
        hierarchy.kept = coarse.kept;
        const std::string line = multires::hierarchy_line(hierarchy);
        if (line.size() <= max_header_line) {
          header.extra.push_back(line);
        } else if (hierarchy_path.empty()) {
          throw Error(ExitCode::usage, "--hierarchy",
                      "the coarse-to-fine relation of " + std::to_string(coarse.kept.size()) +
                          " vertices is too long for a header line: give --hierarchy FILE");
        } else {
          log::message("the hierarchy is too long for a header line: it is only in " +
                       hierarchy_path);
        }

        // Step 4: the coarse shells are copies of the kept vertices.
        OutputFile out(output, true);
        stack::Writer writer(out.stream(), header);
        stack::Frame coarse_frame;
        for (const std::vector<double>& pose : poses) {
          coarse_frame.positions = multires::restrict_positions(pose, coarse.kept);
          writer.write(coarse_frame);
        }
        writer.finish();
        if (!hierarchy_path.empty()) multires::write_hierarchy_file(hierarchy_path, hierarchy);
        out.commit();
        log::message("kept " + std::to_string(coarse.kept.size()) + " of " +
                     std::to_string(fine_count) + " vertices (" +
                     std::to_string(coarse.fixed.size()) + " fixed) in " +
                     std::to_string(poses.size()) + " shells");
        if (coarse.kept.size() > options.target_vertices)
          tool::report_not_converged(
              "decimation", "stopped at " + std::to_string(coarse.kept.size()) +
                                " vertices, above the target " +
                                std::to_string(options.target_vertices) +
                                ": no collapse left that keeps every shell manifold and unflipped");
      });
}
