#include "common/log.h"

#include <unistd.h>

#include <cstdio>
#include <mutex>

#include "common/invocation.h"

namespace shellspline::log {
namespace {

bool quiet_flag = false;
bool progress_shown = false;
std::mutex stderr_mutex;

}  // namespace

void set_quiet(bool quiet) {
  quiet_flag = quiet;
}
bool quiet() {
  return quiet_flag;
}

void message(const std::string& text) {
  if (quiet_flag) return;
  const std::lock_guard<std::mutex> lock(stderr_mutex);
  if (progress_shown) std::fputs("\r\033[K", stderr);
  progress_shown = false;
  std::fprintf(stderr, "%s: %s\n", invocation_tool_name().c_str(), text.c_str());
}

void progress(const std::string& text) {
  if (quiet_flag || !isatty(STDERR_FILENO)) return;
  const std::lock_guard<std::mutex> lock(stderr_mutex);
  std::fprintf(stderr, "\r\033[K%s: %s", invocation_tool_name().c_str(), text.c_str());
  std::fflush(stderr);
  progress_shown = true;
}

void end_progress() {
  const std::lock_guard<std::mutex> lock(stderr_mutex);
  if (!progress_shown) return;
  std::fputs("\r\033[K", stderr);
  progress_shown = false;
}

}  // namespace shellspline::log
