// lta-encode: positions to LΘA descriptors (edge lengths, dihedral angles, areas) per frame.

#include <exception>
#include <future>
#include <memory>
#include <thread>

#include "cl/runtime.h"
#include "common/log.h"
#include "common/output_file.h"
#include "shells/descriptors.h"
#include "stack/frame_stack.h"
#include "tool/tool_main.h"

using namespace shellspline;

namespace {

/// Opens `input` on another thread while this one settles the compute device. With `--device
/// auto` and a large mesh that loads every OpenCL platform's library (PoCL: about 0.04 s), as
/// long as building the mesh's topology. Not the other way round: PoCL's LLVM replaces the
/// alternate signal stack of the thread it runs on, and a discovery thread crashed under
/// AddressSanitizer as it exited. An input error is raised before a device error, as in the
/// other tools.
std::unique_ptr<stack::Reader> open_while_finding_device(const std::string& input) {
  std::unique_ptr<stack::Reader> reader;
  std::exception_ptr input_error;
  std::promise<std::size_t> vertex_count;
  bool header_read = false;
  std::thread opening([&] {
    try {
      reader = std::make_unique<stack::Reader>(input, [&](const stack::Header& header) {
        header_read = true;
        vertex_count.set_value(header.vertex_count);
      });
    } catch (...) {
      input_error = std::current_exception();
      if (!header_read) vertex_count.set_value(0);
    }
  });
  std::exception_ptr device_error;
  try {
    opencl::Runtime::configure_for_mesh(vertex_count.get_future().get());
    opencl::Runtime::instance();
  } catch (...) {
    device_error = std::current_exception();
  }
  opening.join();
  if (input_error) std::rethrow_exception(input_error);
  if (device_error) std::rethrow_exception(device_error);
  return reader;
}

}  // namespace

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
        const std::unique_ptr<stack::Reader> reader = open_while_finding_device(input);
        OutputFile out(output, true);
        opencl::Runtime& runtime = opencl::Runtime::instance();
        shells::encode_lta_stack(*reader, out.stream(), runtime);
        out.commit();
        log::message("encoded " + std::to_string(reader->frames_read()) + " frames on " +
                     runtime.description());
      });
}
