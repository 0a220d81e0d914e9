#pragma once
/// \file
/// Who is running: the tool's name and arguments, recorded once by the tool's main and
/// written into the provenance of every stack the tool produces.

#include <string>
#include <vector>

namespace shellspline {

/// Records the running tool and its command line (argv[1..]).
void set_invocation(std::string tool_name, std::vector<std::string> arguments);

/// The tool's name ("shellspline" before set_invocation).
const std::string& invocation_tool_name();

/// The provenance line of this run: `tool version arg...`, arguments quoted as a shell would need.
std::string invocation_stage();

/// Quotes one word for a POSIX shell when it needs quoting; never contains a newline.
std::string shell_quote(const std::string& word);

}  // namespace shellspline
