// lta-encode: positions to LΘA descriptors (edge lengths, dihedral angles, areas) per frame.

#include "cl/runtime.h"
#include "common/log.h"
#include "common/output_file.h"
#include "shells/descriptors.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "lta-encode",
      "Encode every shell of a positions stack as LΘA descriptors: edge lengths, signed dihedral "
      "angles and triangle areas, in the stack's edge and face order (docs/frame-stack.md). "
      "Angles are 0 on flat and boundary edges, positive where the surface is convex, and "
      "unwrapped over the frames so that none jumps by 2 pi. Keyframes keep their positions. "
      "A non-finite coordinate or a degenerate triangle in any frame is an error (exit 3).",
      "fstack generate bar | lta-encode > keys.lta", true};
  std::string input = "-";
  std::string output = "-";
  return tool::run(
      spec, argc, argv,
      [&](CLI::App& app) {
        app.add_option("input", input, "positions stack (- for stdin)");
        app.add_option("-o,--output", output, "descriptor stack (- for stdout)");
      },
      [&](CLI::App&) {
        stack::Reader reader(input);
        OutputFile out(output, true);
        opencl::Runtime& runtime = opencl::Runtime::instance();
        shells::encode_lta_stack(reader, out.stream(), runtime);
        out.commit();
        log::message("encoded " + std::to_string(reader.frames_read()) + " frames on " +
                     runtime.description());
      });
}
