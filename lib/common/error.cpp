#include "common/error.h"

#include <cerrno>
#include <cstring>

namespace shellspline {

Error::Error(ExitCode code, std::string where, std::string what)
    : std::runtime_error(where.empty() ? what : where + ": " + what),
      code_(code),
      where_(std::move(where)),
      problem_(std::move(what)) {}

void throw_bad_input(const std::string& where, const std::string& what) {
  throw Error(ExitCode::bad_input, where, what);
}

void throw_io_error(const std::string& where, const std::string& what) {
  const int saved_errno = errno;
  if (saved_errno != 0)
    throw Error(ExitCode::other, where, what + " (" + std::strerror(saved_errno) + ")");
  throw Error(ExitCode::other, where, what);
}

}  // namespace shellspline
