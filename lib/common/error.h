#pragma once
/// \file
/// The one error type of the toolkit and the exit codes every tool uses.

#include <stdexcept>
#include <string>

namespace shellspline {

/// Exit codes shared by every tool (documented in README.md).
enum class ExitCode : int {
  success = 0,
  other = 1,          ///< anything else, e.g. I/O failures
  usage = 2,          ///< bad command line
  bad_input = 3,      ///< malformed stack, mesh or parameters
  not_converged = 4,  ///< a solver stopped before its tolerance
  device = 5,         ///< OpenCL or device failure
};

/// An error a tool reports as one line `tool: where: what`.
class Error : public std::runtime_error {
 public:
  /// \param code  exit code the tool ends with
  /// \param where the file, frame, field or stage the problem is in
  /// \param what  what is wrong, in words a user can act on
  Error(ExitCode code, std::string where, std::string what);

  ExitCode code() const { return code_; }
  const std::string& where() const { return where_; }
  const std::string& problem() const { return problem_; }

 private:
  ExitCode code_;
  std::string where_;
  std::string problem_;
};

/// Shorthand for the most common error: the input is malformed.
[[noreturn]] void throw_bad_input(const std::string& where, const std::string& what);
/// Shorthand for an I/O failure (exit code 1), with errno's text appended when set.
[[noreturn]] void throw_io_error(const std::string& where, const std::string& what);

}  // namespace shellspline
