// lta-encode: positions to LΘA descriptors (edge lengths, dihedral angles, areas) per frame.

#include "cl/runtime.h"
#include "common/output_file.h"
#include "mesh/validate.h"
#include "shells/descriptors.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

int main(int argc, char** argv) {
  const tool::ToolSpec spec{
      "lta-encode",
      "Encode every shell of a positions stack as LΘA descriptors: edge lengths, signed dihedral "
      "angles (unwrapped over the frames) and triangle areas. Keyframes keep their positions.",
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
        reader.require_kind(stack::Kind::positions);
        stack::Header header = reader.header();
        header.kind = stack::Kind::lta;
        OutputFile out(output, true);
        stack::Writer writer(out.stream(), header);
        shells::DescriptorEvaluator evaluator(reader.topology(), opencl::Runtime::instance());
        stack::Frame in_frame;
        stack::Frame out_frame;
        shells::Descriptors descriptors;
        std::vector<double> previous_angles;
        while (reader.next(in_frame)) {
          const std::size_t index = reader.frames_read() - 1;
          mesh::check_shell(reader.topology(), in_frame.positions,
                            reader.name() + ": frame " + std::to_string(index));
          evaluator.evaluate(in_frame.positions, descriptors);
          if (!previous_angles.empty()) shells::unwrap_angles(descriptors.angles, previous_angles);
          previous_angles = descriptors.angles;
          out_frame.lengths.swap(descriptors.lengths);
          out_frame.angles.swap(descriptors.angles);
          out_frame.areas.swap(descriptors.areas);
          out_frame.positions.clear();
          if (header.frames[index].key) out_frame.positions.swap(in_frame.positions);
          writer.write(out_frame);
          descriptors.lengths.swap(out_frame.lengths);
          descriptors.angles.swap(out_frame.angles);
          descriptors.areas.swap(out_frame.areas);
        }
        writer.finish();
        out.commit();
      });
}
