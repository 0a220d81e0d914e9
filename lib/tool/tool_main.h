#pragma once
/// \file
/// The anatomy every tool shares: CLI11 parsing, --version (toolkit and format version),
/// --help with an example, -q, --device/--list-devices for tools with kernels, and one
/// error line `tool: where: what` with the documented exit code.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

#include "shells/shell_parameters.h"

namespace shellspline::tool {

/// What a tool says about itself.
struct ToolSpec {
  std::string name;          ///< e.g. "lta-encode"
  std::string summary;       ///< one line for --help
  std::string example;       ///< shown at the end of --help
  bool uses_device = false;  ///< adds --device and --list-devices
};

/// Parses the command line with the options `define` adds, then runs `body`.
/// \return the process exit code (see README.md, "Exit codes").
int run(const ToolSpec& spec, int argc, char** argv, const std::function<void(CLI::App&)>& define,
        const std::function<void(CLI::App&)>& body);

/// Marks the run as finished but not converged: run() then prints `tool: where: what` and
/// returns exit code 4 after the body has completed (and committed its output, which is the
/// best result reached).
void report_not_converged(const std::string& where, const std::string& what);

/// Marks a completed run as a negative answer: run() returns 1 after the body has finished,
/// prints nothing and removes no output (`fstack diff`: the stacks differ beyond the tolerance).
void report_differs();

/// Adds --mu, --lambda and --eta (the energy's weights; unset: the stack's, else the defaults).
void add_parameter_options(CLI::App& app, shells::ParameterOverrides& overrides);

/// The version line every tool prints.
std::string version_line(const std::string& tool_name);

}  // namespace shellspline::tool
