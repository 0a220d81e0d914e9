// fstack: the frame-stack utility (pack, unpack, info, cat, select, ...).

#include <cstdio>
#include <sstream>

#include "common/error.h"
#include "common/log.h"
#include "common/output_file.h"
#include "mesh/synthetic.h"
#include "mesh/topology.h"
#include "stack/compare.h"
#include "stack/describe.h"
#include "stack/edit.h"
#include "stack/frame_stack.h"
#include "stack/pack.h"
#include "stack/point_cache.h"
#include "tool/tool_main.h"

using namespace shellspline;

namespace {

std::vector<std::int64_t> parse_times(const std::string& text) {
  std::vector<std::int64_t> times;
  std::stringstream words(text);
  std::string word;
  while (std::getline(words, word, ',')) {
    const bool negative = !word.empty() && word[0] == '-';
    const std::string digits = negative ? word.substr(1) : word;
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos ||
        digits.size() > 18)
      throw Error(ExitCode::usage, "--at", "'" + word + "' is not an integer time");
    times.push_back(negative ? -std::stoll(digits) : std::stoll(digits));
  }
  return times;
}

}  // namespace

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "fstack",
      "The frame-stack utility: pack meshes into a stack, unpack it, inspect, compare, join and "
      "select frames, export point caches.",
      "fstack pack --at 0,10,20 --fixed mask.txt a.ply b.ply c.ply > keys.fs && fstack info "
      "keys.fs",
      false};

  std::string output = "-";
  std::vector<std::string> paths;
  std::string times, fixed_mask, pattern, range;
  bool json = false, by_time = false, keys_only = false, not_keys = false;
  std::string input = "-";
  std::string set_name;
  std::string cache_format;
  double fps = 24;
  stack::CompareOptions compare;

  return tool::run(
      spec, argc, argv,
      [&](CLI::App& app) {
        app.require_subcommand(1);
        CLI::App* pack =
            app.add_subcommand("pack", "meshes (OBJ, PLY, OFF, STL) to a positions stack");
        pack->add_option("meshes", paths, "mesh files, one frame each")->required();
        pack->add_option("--at", times, "comma-separated frame times (default 0,1,2,...)");
        pack->add_option("--fixed", fixed_mask, "file of fixed vertex indices ('#' comments)");
        pack->add_flag("--not-key", not_keys, "do not flag the frames as keyframes");
        pack->add_option("-o,--output", output, "output stack (- for stdout)");
        pack->footer(
            "Every mesh must list the same faces in the same order (the first difference is "
            "named) and be a consistently oriented manifold without degenerate triangles. OBJ, "
            "OFF and PLY (ASCII or binary, any scalar type) are read exactly as written; STL "
            "(through OpenMesh) has float32 coordinates and vertices merged by position.\n"
            "Example: fstack pack --at 0,10,20 a.ply b.ply c.ply > keys.fs");

        CLI::App* unpack = app.add_subcommand("unpack", "a stack's shells to mesh files");
        unpack->add_option("input", input, "stack (- for stdin)")->required();
        unpack
            ->add_option("pattern", pattern,
                         "file name with %d for the frame time, e.g. out/f-%04d.ply")
            ->required();
        unpack->footer(
            "The format comes from the extension. OBJ and OFF (shortest decimals that read back "
            "to the same doubles) and PLY (binary, double coordinates) keep every coordinate "
            "exactly, so unpack and pack round-trip; STL stores float32 and no shared vertices. "
            "Of an lta stack, the keyframes (which keep positions) are written. The files "
            "appear together once the whole stack has been verified.\n"
            "Example: fstack unpack path.fs out/frame-%04d.obj");

        CLI::App* info = app.add_subcommand("info", "describe a stack and verify every frame");
        info->add_option("input", input, "stack (- for stdin)");
        info->add_flag("--json", json, "one JSON object");
        info->footer("Example: fstack info --json keys.fs");

        CLI::App* cat = app.add_subcommand("cat", "join stacks of one mesh, frames in order");
        cat->add_option("inputs", paths, "stacks")->required();
        cat->add_option("-o,--output", output, "output stack (- for stdout)");
        cat->footer("Example: fstack cat part1.fs part2.fs > whole.fs");

        CLI::App* generate =
            app.add_subcommand("generate", "the paper's synthetic keyframes as a positions stack");
        generate
            ->add_option("set", set_name, "ellipsoids (Fig. 3), hexagon (Fig. 10) or bar (Fig. 4)")
            ->required()
            ->check(CLI::IsMember({"ellipsoids", "hexagon", "bar"}));
        generate->add_option("-o,--output", output, "output stack (- for stdout)");
        generate->footer("Example: fstack generate bar | fstack info");

        CLI::App* select = app.add_subcommand("select", "keep some frames");
        select
            ->add_option("range", range,
                         "inclusive frame indices: 3:7, 5, :4, 10:, or a comma list")
            ->required();
        select->add_option("input", input, "stack (- for stdin)");
        select->add_flag("--times", by_time, "the range is frame times, not indices");
        select->add_flag("--keys", keys_only, "keep only keyframes (range ':' for all of them)");
        select->add_option("-o,--output", output, "output stack (- for stdout)");
        select->footer("Example: fstack select 0:9 path.fs > first-ten.fs");

        CLI::App* diff = app.add_subcommand(
            "diff", "per-frame max and RMS differences of two stacks of one mesh");
        diff->add_option("stacks", paths, "the two stacks, A and B (- for stdin, once)")
            ->required()
            ->expected(2);
        diff->add_option("--tol", compare.tolerance,
                         "largest difference that still matches (default 0)")
            ->check(CLI::NonNegativeNumber);
        diff->add_flag(
            "--rigid", compare.rigid,
            "align each frame of B to A (rotation and translation) first; lta stacks are "
            "compared as they are, their descriptors being rigid-invariant");
        diff->footer(
            "Frames are paired in stack order. Positions: Euclidean vertex distances; lta: "
            "absolute "
            "differences of lengths, angles and areas (each block reported). Both stacks need the "
            "same kind and connectivity.\nExit status: 0 within the tolerance, 1 beyond it (or "
            "frame "
            "counts or times differ); errors still exit 2 (usage) or 3 (bad input).\n"
            "Example: fstack diff --rigid --tol 1e-9 a.fs b.fs");

        CLI::App* export_cache = app.add_subcommand(
            "export", "a positions stack as a point cache (PC2 or MDD, see docs/point-caches.md)");
        export_cache
            ->add_option("--format", cache_format, "pc2 (little-endian) or mdd (big-endian)")
            ->required()
            ->check(CLI::IsMember({"pc2", "mdd"}));
        export_cache->add_option("--fps", fps, "frames per second for MDD frame times (default 24)")
            ->check(CLI::PositiveNumber);
        export_cache->add_option("input", input, "positions stack (- for stdin)");
        export_cache->add_option("-o,--output", output, "point cache (- for stdout)");
        export_cache->footer(
            "PC2 samples start at the first frame time, spaced by the (equal) frame spacing; MDD "
            "keeps each frame's time / fps in seconds. Coordinates become float32.\n"
            "Example: fstack export --format pc2 path.fs > anim.pc2");
      },
      [&](CLI::App& app) {
        const std::string command = app.get_subcommands().front()->get_name();
        if (command == "pack") {
          stack::PackOptions options;
          options.times = parse_times(times);
          options.fixed_mask = fixed_mask;
          options.keyframes = !not_keys;
          OutputFile out(output, true);
          stack::pack(paths, options, out.stream());
          out.commit();
        } else if (command == "unpack") {
          const std::vector<std::string> written = stack::unpack(input, pattern);
          log::message("wrote " + std::to_string(written.size()) + " meshes");
        } else if (command == "info") {
          stack::Reader reader(input);
          std::fputs(stack::describe(reader, json).c_str(), stdout);
        } else if (command == "cat") {
          OutputFile out(output, true);
          stack::concatenate(paths, out.stream());
          out.commit();
        } else if (command == "generate") {
          const mesh::KeyframeSet set = mesh::synthetic_keyframes(set_name);
          stack::Header header;
          header.vertex_count = set.poses.front().size() / 3;
          header.faces = set.faces;
          header.edge_count =
              mesh::build_topology(header.vertex_count, set.faces, set_name).edge_count();
          header.fixed = set.fixed;
          header.period = set.period;
          for (const std::int64_t time : set.times) header.frames.push_back({time, true});
          OutputFile out(output, true);
          stack::Writer writer(out.stream(), header);
          stack::Frame frame;
          for (const std::vector<double>& pose : set.poses) {
            frame.positions = pose;
            writer.write(frame);
          }
          writer.finish();
          out.commit();
        } else if (command == "diff") {
          if (paths[0] == "-" && paths[1] == "-")
            throw Error(ExitCode::usage, "diff", "only one of the two stacks can be stdin");
          const stack::Comparison comparison = stack::compare_stacks(paths[0], paths[1], compare);
          std::fputs(stack::format_comparison(comparison, compare).c_str(), stdout);
          if (!comparison.within_tolerance) tool::report_differs();
        } else if (command == "export") {
          stack::PointCacheOptions options;
          options.format = stack::parse_point_cache_format(cache_format);
          options.fps = fps;
          OutputFile out(output, true);
          stack::export_point_cache(input, options, out.stream());
          out.commit();
        } else if (command == "select") {
          stack::Selection selection = stack::parse_selection(range);
          selection.by_time = by_time;
          selection.keys_only = keys_only;
          OutputFile out(output, true);
          stack::select(input, selection, out.stream());
          out.commit();
        }
      });
}
