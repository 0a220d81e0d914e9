#include "common/invocation.h"

#include "shellspline/version.h"

namespace shellspline {
namespace {

std::string tool_name = "shellspline";
std::vector<std::string> tool_arguments;

}  // namespace

void set_invocation(std::string name, std::vector<std::string> arguments) {
  tool_name = std::move(name);
  tool_arguments = std::move(arguments);
}

const std::string& invocation_tool_name() {
  return tool_name;
}

std::string invocation_stage() {
  std::string line = tool_name + " " + toolkit_version;
  for (const std::string& argument : tool_arguments) line += " " + shell_quote(argument);
  return line;
}

std::string shell_quote(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of(
                                          "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                          "0123456789-_.,/:=+%@") == std::string::npos;
  if (plain) return word;
  std::string quoted = "'";
  for (const char c : word) {
    if (c == '\'') {
      quoted += "'\\''";
    } else if (c == '\n') {
      quoted += "'$'\\n''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

}  // namespace shellspline
