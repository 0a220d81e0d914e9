#include "tool/tool_main.h"

#include <cstdio>
#include <iostream>
#include <new>

#include "cl/runtime.h"
#include "common/error.h"
#include "common/invocation.h"
#include "common/log.h"
#include "common/output_file.h"
#include "shellspline/version.h"
#include "solve/library_threads.h"

namespace shellspline::tool {
namespace {

std::string not_converged_message;
bool differs = false;

void print_error(const std::string& tool_name, const std::string& text) {
  log::end_progress();
  std::fprintf(stderr, "%s: %s\n", tool_name.c_str(), text.c_str());
}

void print_devices() {
  std::printf("cpu\tthe CPU path (OpenMP)\n");
  for (const opencl::DeviceInfo& device : opencl::list_devices())
    std::printf("opencl:%zu\t%s (%s, %s, %s device)%s\n", device.index, device.name.c_str(),
                device.platform.c_str(), device.version.c_str(), device.cpu ? "CPU" : "non-CPU",
                device.double_precision ? "" : " [no double precision: unusable]");
}

}  // namespace

void report_not_converged(const std::string& where, const std::string& what) {
  not_converged_message = where.empty() ? what : where + ": " + what;
}

void report_differs() {
  differs = true;
}

std::string version_line(const std::string& tool_name) {
  return tool_name + " (shellspline) " + toolkit_version + ", frame-stack format " +
         std::to_string(frame_stack_version_major) + "." +
         std::to_string(frame_stack_version_minor);
}

namespace {

/// Whether the command line names an output other than stdout (-o FILE, -oFILE, --output FILE,
/// --output=FILE): then a shell's `> file` holds messages, not the output, and a failure must
/// not remove it.
bool names_output_file(const std::vector<std::string>& arguments) {
  for (std::size_t a = 0; a < arguments.size(); ++a) {
    const std::string& argument = arguments[a];
    std::string value;
    if (argument == "-o" || argument == "--output")
      value = a + 1 < arguments.size() ? arguments[a + 1] : "-";
    else if (argument.rfind("--output=", 0) == 0)
      value = argument.substr(9);
    else if (argument.size() > 2 && argument.rfind("-o", 0) == 0)
      value = argument.substr(2);
    else
      continue;
    if (value != "-") return true;
  }
  return false;
}

}  // namespace

int run(const ToolSpec& spec, int argc, char** argv, const std::function<void(CLI::App&)>& define,
        const std::function<void(CLI::App&)>& body) {
  const std::vector<std::string> arguments(argv + 1, argv + argc);
  set_invocation(spec.name, arguments);
  StdoutGuard stdout_guard(!names_output_file(arguments));
  CLI::App app(spec.summary, spec.name);
  app.fallthrough();  // -q, --device and the like also work after a subcommand
  app.set_version_flag("--version", version_line(spec.name));
  app.footer("Example:\n  " + spec.example +
             "\n\nExit codes: 0 success, 1 I/O or other failure, 2 usage, 3 bad input, "
             "4 not converged, 5 OpenCL/device failure.");
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "no messages on stderr (errors still print)");
  std::string device;
  bool want_device_list = false;
  if (spec.uses_device) {
    app.add_option("--device", device,
                   "where element kernels run: auto, cpu, opencl or opencl:N (default: $" +
                       std::string(opencl::device_environment_variable) + " or auto)");
    app.add_flag("--list-devices", want_device_list, "list the compute devices and exit");
  }
  try {
    define(app);
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp&) {
      std::cout << app.help();
      return 0;
    } catch (const CLI::CallForAllHelp&) {
      std::cout << app.help("", CLI::AppFormatMode::All);
      return 0;
    } catch (const CLI::CallForVersion&) {
      std::cout << version_line(spec.name) << "\n";
      return 0;
    } catch (const CLI::ParseError& error) {
      stdout_guard.remove_output();
      print_error(spec.name, std::string("usage: ") + error.what() + " (see --help)");
      return static_cast<int>(ExitCode::usage);
    }
    log::set_quiet(quiet);
    if (want_device_list) {
      print_devices();
      return 0;
    }
    if (spec.uses_device)
      opencl::Runtime::configure(device.empty() ? opencl::device_request_from_environment()
                                                : opencl::parse_device_request(device));
    solve::use_serial_blas_unless_asked();
    body(app);
    log::end_progress();
    if (!not_converged_message.empty()) {
      print_error(spec.name, not_converged_message);
      return static_cast<int>(ExitCode::not_converged);
    }
    return differs ? 1 : 0;
  } catch (const Error& error) {
    stdout_guard.remove_output();
    print_error(spec.name, error.what());
    return static_cast<int>(error.code());
  } catch (const std::bad_alloc&) {
    stdout_guard.remove_output();
    print_error(spec.name, "out of memory");
    return static_cast<int>(ExitCode::other);
  } catch (const std::exception& error) {
    stdout_guard.remove_output();
    print_error(spec.name, std::string("internal error: ") + error.what());
    return static_cast<int>(ExitCode::other);
  }
}

void add_parameter_options(CLI::App& app, shells::ParameterOverrides& overrides) {
  app.add_option("--mu", overrides.mu, "length (membrane) weight (default: the stack's, else 1)");
  app.add_option("--lambda", overrides.lambda, "area weight (default: the stack's, else 1)");
  app.add_option("--eta", overrides.eta, "bending weight (default: the stack's, else 1e-3)");
}

}  // namespace shellspline::tool
