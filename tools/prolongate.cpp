// prolongate: coarse shells to the fine mesh by detail transfer (paper, section 8; Fröhlich &
// Botsch 2011, Fig. 11).

#include <omp.h>

#include "common/error.h"
#include "common/log.h"
#include "common/output_file.h"
#include "common/parallel.h"
#include "mesh/validate.h"
#include "multires/hierarchy.h"
#include "multires/prolongate.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "prolongate",
      "Prolongate a coarse positions stack (made from shell-decimate's output) to the fine mesh: "
      "a smooth base surface through the coarse vertices plus the fine keyframes' details, "
      "blended over time. Degenerate triangles are repaired locally and counted.",
      "prolongate --fine keys.fs coarse-path.fs > fine-path.fs", false};
  std::string input = "-";
  std::string output = "-";
  std::string fine_path;
  std::string hierarchy_path;
  std::string blend = "spline";
  bool no_repair = false;
  return tool::run(
      spec, argc, argv,
      [&](CLI::App& app) {
        app.add_option("input", input, "coarse positions stack (- for stdin)");
        app.add_option("-o,--output", output, "fine positions stack (- for stdout)");
        app.add_option("--fine", fine_path, "the fine keyframes that were decimated")->required();
        app.add_option("--hierarchy", hierarchy_path,
                       "coarse-to-fine relation written by shell-decimate --hierarchy (default: "
                       "the coarse stack's last 'hierarchy' header line)");
        app.add_option("--blend", blend,
                       "how details are blended between keyframes: spline (C2 cubic) or linear")
            ->check(CLI::IsMember({"spline", "linear"}))
            ->capture_default_str();
        app.add_flag("--no-repair", no_repair, "count degenerate triangles but do not repair them");
      },
      [&](CLI::App&) {
        // Step 1: the fine keyframes.
        stack::Reader fine_reader(fine_path);
        fine_reader.require_kind(stack::Kind::positions);
        const mesh::Topology& fine = fine_reader.topology();
        std::vector<std::int64_t> key_times;
        std::vector<std::vector<double>> key_poses;
        stack::Frame frame;
        while (fine_reader.next(frame)) {
          const std::size_t index = fine_reader.frames_read() - 1;
          if (!fine_reader.header().frames[index].key) continue;
          mesh::check_shell(fine, frame.positions,
                            fine_reader.name() + ": frame " + std::to_string(index));
          key_times.push_back(fine_reader.header().frames[index].time);
          key_poses.push_back(std::move(frame.positions));
        }
        if (key_poses.empty())
          throw_bad_input(fine_reader.name(), "the fine stack has no keyframes");

        // Step 2: the coarse stack and the hierarchy that relates it to the fine mesh.
        stack::Reader reader(input);
        reader.require_kind(stack::Kind::positions);
        stack::Header header = reader.header();
        const std::optional<std::size_t> line = multires::last_hierarchy_line(header.extra);
        multires::Hierarchy hierarchy;
        if (!hierarchy_path.empty()) {
          hierarchy = multires::read_hierarchy_file(hierarchy_path);
        } else if (line) {
          hierarchy =
              multires::parse_hierarchy_line(header.extra[*line], reader.name() + ": header");
        } else {
          throw_bad_input(reader.name(),
                          "the header has no 'hierarchy' line (was the stack made "
                          "from shell-decimate's output?); give --hierarchy FILE");
        }
        multires::check_hierarchy(hierarchy, fine.vertex_count, fine.faces,
                                  reader.header().vertex_count, reader.header().faces,
                                  hierarchy_path.empty() ? reader.name() : hierarchy_path);

        // Step 3: set up once: base-surface factorization, keyframe details.
        multires::ProlongationOptions options;
        options.blend =
            blend == "linear" ? multires::BlendKind::linear : multires::BlendKind::spline;
        options.repair = !no_repair;
        const multires::Prolongation prolongation(fine, fine_reader.header().fixed, key_times,
                                                  key_poses, hierarchy.kept, header.period,
                                                  options);

        // Step 4: the fine header: fine mesh, the coarse path's frames; the hierarchy line that
        // was used no longer applies (a finer level's line, if any, stays).
        header.vertex_count = fine.vertex_count;
        header.faces = fine.faces;
        header.edge_count = fine.edge_count();
        header.fixed = fine_reader.header().fixed;
        if (line &&
            (hierarchy_path.empty() || header.extra[*line] == multires::hierarchy_line(hierarchy)))
          header.extra.erase(header.extra.begin() + std::ptrdiff_t(*line));

        // Step 5: frames in parallel batches, written in order.
        OutputFile out(output, true);
        stack::Writer writer(out.stream(), header);
        const std::size_t batch_size = 2 * std::size_t(std::max(1, omp_get_max_threads()));
        std::vector<stack::Frame> coarse_frames(batch_size), fine_frames(batch_size);
        std::vector<std::int64_t> times(batch_size);
        std::vector<multires::ProlongationReport> reports(batch_size);
        std::size_t degenerate = 0, remaining = 0, degenerate_frames = 0, frames_done = 0;
        for (bool more = true; more;) {
          std::size_t count = 0;
          while (count < batch_size && (more = reader.next(coarse_frames[count]))) {
            times[count] = header.frames[reader.frames_read() - 1].time;
            ++count;
          }
          parallel_for_dynamic(count, [&](std::size_t b) {
            reports[b] = prolongation.prolongate(times[b], coarse_frames[b].positions,
                                                 fine_frames[b].positions);
          });
          for (std::size_t b = 0; b < count; ++b) {
            writer.write(fine_frames[b]);
            degenerate += reports[b].degenerate;
            remaining += reports[b].remaining;
            degenerate_frames += reports[b].degenerate > 0 ? 1 : 0;
          }
          frames_done += count;
        }
        writer.finish();
        out.commit();
        log::message("prolongated " + std::to_string(frames_done) + " frames to " +
                     std::to_string(fine.vertex_count) + " vertices; " +
                     std::to_string(degenerate) + " degenerate triangles in " +
                     std::to_string(degenerate_frames) + " frames" +
                     (options.repair ? ", " + std::to_string(degenerate - remaining) +
                                           " repaired, " + std::to_string(remaining) + " left"
                                     : " (not repaired: --no-repair)"));
      });
}
