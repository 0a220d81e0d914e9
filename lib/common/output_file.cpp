#include "common/output_file.h"

#include <fcntl.h>
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <vector>

#include "common/error.h"

namespace shellspline {
namespace {

/// The path of stdout when it is a regular file that is still empty, else "".
std::string empty_regular_stdout_path() {
  struct stat info {};
  if (fstat(STDOUT_FILENO, &info) != 0 || !S_ISREG(info.st_mode) || info.st_size != 0) return {};
  char target[PATH_MAX];
  const ssize_t length = readlink("/proc/self/fd/1", target, sizeof target - 1);
  if (length <= 0) return {};
  target[length] = '\0';
  struct stat named {};
  if (stat(target, &named) != 0 || named.st_ino != info.st_ino || named.st_dev != info.st_dev)
    return {};
  return target;
}

/// Whether `path` names an existing file that is neither regular nor a folder: a device such
/// as /dev/null, a FIFO, a socket. Such outputs are written in place; renaming a temporary file
/// onto them would replace the device (as root, even /dev/null).
bool is_special_file(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0 && !S_ISREG(info.st_mode) && !S_ISDIR(info.st_mode);
}

}  // namespace

TemporaryPath::TemporaryPath(std::string final_path) : final_path_(std::move(final_path)) {
  if (is_special_file(final_path_))
    throw_io_error(final_path_, "is a device, FIFO or socket, not a file this tool can replace");
  const std::size_t slash = final_path_.find_last_of('/');
  const std::string folder = slash == std::string::npos ? "" : final_path_.substr(0, slash + 1);
  const std::string base = final_path_.substr(folder.size());
  const std::size_t dot = base.find_last_of('.');
  const std::string extension = dot == std::string::npos || dot == 0 ? "" : base.substr(dot);
  std::string pattern = folder + "." + base + ".tmp.XXXXXX" + extension;
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  errno = 0;
  const int fd = mkstemps(buffer.data(), static_cast<int>(extension.size()));
  if (fd < 0) throw_io_error(final_path_, "cannot create a temporary file beside it");
  ::close(fd);
  temporary_path_ = buffer.data();
}

TemporaryPath::~TemporaryPath() {
  if (!committed_) ::unlink(temporary_path_.c_str());
}

void TemporaryPath::commit() {
  errno = 0;
  if (std::rename(temporary_path_.c_str(), final_path_.c_str()) != 0)
    throw_io_error(final_path_, "cannot rename the temporary file into place");
  committed_ = true;
}

OutputFile::OutputFile(const std::string& path, bool binary) {
  if (path == "-") {
    if (binary && isatty(STDOUT_FILENO))
      throw Error(ExitCode::usage, "stdout",
                  "refusing to write binary data to a terminal; redirect it or use -o FILE");
    stream_ = std::make_unique<OutputStream>(STDOUT_FILENO, "stdout");
    return;
  }
  if (is_special_file(path)) {
    errno = 0;
    fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0) throw_io_error(path, "cannot open for writing");
    if (binary && isatty(fd_)) {
      ::close(fd_);
      throw Error(ExitCode::usage, path, "refusing to write binary data to a terminal");
    }
    stream_ = std::make_unique<OutputStream>(fd_, path);
    return;
  }
  temporary_ = std::make_unique<TemporaryPath>(path);
  errno = 0;
  fd_ = ::open(temporary_->path().c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd_ < 0) throw_io_error(path, "cannot open for writing");
  stream_ = std::make_unique<OutputStream>(fd_, path);
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
}

void OutputFile::commit() {
  stream_->flush();
  if (fd_ < 0) return;
  errno = 0;
  if (::close(fd_) != 0) throw_io_error(stream_->name(), "close failed");
  fd_ = -1;
  if (temporary_) temporary_->commit();
}

StdoutGuard::StdoutGuard(bool stdout_is_output)
    : path_(stdout_is_output ? empty_regular_stdout_path() : std::string()) {}

void StdoutGuard::remove_output() {
  if (path_.empty()) return;
  if (ftruncate(STDOUT_FILENO, 0) == 0) ::unlink(path_.c_str());
  path_.clear();
}

}  // namespace shellspline
