#pragma once
/// \file
/// Diagnostics on stderr: messages unless -q, progress only when stderr is a terminal.

#include <string>

namespace shellspline::log {

/// Silences messages and progress (the tools' -q).
void set_quiet(bool quiet);
bool quiet();

/// One line on stderr, prefixed with the tool's name, unless quiet.
void message(const std::string& text);

/// A transient progress line on stderr, shown only on a terminal and unless quiet.
void progress(const std::string& text);
/// Clears a progress line, if one is shown.
void end_progress();

}  // namespace shellspline::log
