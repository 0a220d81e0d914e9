// stack-diff: how far apart two stacks of one mesh are, block by block.

#include <cstdio>

#include "stack/difference.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "stack-diff",
      "Compare two stacks of one mesh frame by frame (frames matched by time): for positions, "
      "lengths, angles and areas, the largest l2 norm of a frame's difference, the largest single "
      "difference and the largest relative l2 difference. One line per block both stacks have.",
      "stack-diff spline-1.fs spline-2.fs", false};
  std::string first, second;
  bool json = false;
  return tool::run(
      spec, argc, argv,
      [&](CLI::App& app) {
        app.add_option("a", first, "first stack")->required();
        app.add_option("b", second, "second stack")->required();
        app.add_flag("--json", json, "one JSON object");
      },
      [&](CLI::App&) {
        stack::Reader a(first);
        stack::Reader b(second);
        const std::vector<stack::BlockDifference> blocks = stack::compare_stacks(a, b);
        bool any = false;
        if (json) std::printf("{");
        for (const stack::BlockDifference& block : blocks) {
          if (block.frames == 0) continue;
          const std::string tag(block.tag.begin(), block.tag.end());
          if (json)
            std::printf(
                "%s\"%s\": {\"max_l2\": %.17g, \"max_abs\": %.17g, \"max_relative\": %.17g, "
                "\"frames\": %zu}",
                any ? ", " : "", tag.c_str(), block.max_l2, block.max_abs, block.max_relative,
                block.frames);
          else
            std::printf("%s max_l2 %.6e max_abs %.6e max_relative %.6e frames %zu\n", tag.c_str(),
                        block.max_l2, block.max_abs, block.max_relative, block.frames);
          any = true;
        }
        if (json) std::printf("}\n");
      });
}
