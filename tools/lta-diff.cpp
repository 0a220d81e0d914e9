// lta-diff: the changes between two stacks of one mesh that the LΘA fixpoint iteration reports
// (Fig. 9), and faces that flip or degenerate.

#include <cstdio>

#include "lta/changes.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "lta-diff",
      "Compare two stacks of one mesh frame by frame (frames matched by time): for positions, "
      "lengths, angles and areas, the largest l2 norm of a frame's difference, the largest single "
      "difference and the largest relative l2 difference; for positions also the most faces of "
      "one frame of b that are flipped against a or degenerate. One line per block both stacks "
      "have.",
      "lta-diff shells-1.fs shells-2.fs && lta-diff --offset 1 spline.fs spline.fs", false};
  std::string first, second;
  bool json = false;
  lta::ChangeOptions options;
  return tool::run(
      spec, argc, argv,
      [&](CLI::App& app) {
        app.add_option("a", first, "first stack")->required();
        app.add_option("b", second, "second stack")->required();
        app.add_flag("--json", json, "one JSON object");
        app.add_option(
            "--offset", options.offset,
            "compare a's frame at time t with b's at time t + OFFSET (e.g. 1 with a = b: "
            "consecutive frames)");
      },
      [&](CLI::App&) {
        stack::Reader a(first);
        stack::Reader b(second);
        const std::vector<lta::BlockChange> blocks = lta::measure_changes(a, b, options);
        bool any = false;
        if (json) std::printf("{");
        for (const lta::BlockChange& block : blocks) {
          if (block.frames == 0) continue;
          const std::string tag(block.tag.begin(), block.tag.end());
          if (json)
            std::printf(
                "%s\"%s\": {\"max_l2\": %.17g, \"max_abs\": %.17g, \"max_relative\": %.17g, "
                "\"frames\": %zu",
                any ? ", " : "", tag.c_str(), block.max_l2, block.max_abs, block.max_relative,
                block.frames);
          else
            std::printf("%s max_l2 %.6e max_abs %.6e max_relative %.6e frames %zu", tag.c_str(),
                        block.max_l2, block.max_abs, block.max_relative, block.frames);
          if (block.tag == stack::tag_positions)
            std::printf(json ? ", \"max_flipped_faces\": %zu, \"max_degenerate_faces\": %zu"
                             : " flipped %zu degenerate %zu",
                        block.max_flipped_faces, block.max_degenerate_faces);
          std::printf(json ? "}" : "\n");
          any = true;
        }
        if (json) std::printf("}\n");
      });
}
