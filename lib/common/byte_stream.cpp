#include "common/byte_stream.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/error.h"

namespace shellspline {
namespace {

/// Reads through the buffer are copied twice, so it is kept small: reads at least this large
/// go straight to their destination, and a frame's blocks are larger.
constexpr std::size_t input_buffer_size = std::size_t{1} << 16;
constexpr std::size_t output_buffer_size = std::size_t{1} << 20;

}  // namespace

InputStream::InputStream(const std::string& path) : buffer_(new unsigned char[input_buffer_size]) {
  if (path == "-") {
    name_ = "stdin";
    fd_ = STDIN_FILENO;
    if (isatty(fd_)) throw Error(ExitCode::usage, name_, "no input: stdin is a terminal");
  } else {
    name_ = path;
    errno = 0;
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw_io_error(path, "cannot open");
    owns_fd_ = true;
  }
  struct stat info {};
  if (fstat(fd_, &info) == 0 && S_ISREG(info.st_mode)) {
    const off_t offset = lseek(fd_, 0, SEEK_CUR);
    if (offset >= 0 && offset <= info.st_size)
      total_size_ = static_cast<std::uint64_t>(info.st_size - offset);
  }
}

InputStream::~InputStream() {
  if (owns_fd_) ::close(fd_);
}

bool InputStream::fill() {
  buffer_begin_ = 0;
  buffer_end_ = 0;
  for (;;) {
    const ssize_t got = ::read(fd_, buffer_.get(), input_buffer_size);
    if (got > 0) {
      buffer_end_ = static_cast<std::size_t>(got);
      return true;
    }
    if (got == 0) return false;
    if (errno != EINTR) throw_io_error(name_, "read failed");
  }
}

std::size_t InputStream::read_some(void* destination, std::size_t size) {
  auto* out = static_cast<unsigned char*>(destination);
  std::size_t done = 0;
  while (done < size) {
    if (buffer_begin_ < buffer_end_) {
      const std::size_t take = std::min(size - done, buffer_end_ - buffer_begin_);
      std::memcpy(out + done, buffer_.get() + buffer_begin_, take);
      buffer_begin_ += take;
      done += take;
      continue;
    }
    if (size - done >= input_buffer_size) {
      // Large reads go straight to the destination.
      const ssize_t got = ::read(fd_, out + done, size - done);
      if (got > 0) {
        done += static_cast<std::size_t>(got);
        continue;
      }
      if (got == 0) break;
      if (errno == EINTR) continue;
      throw_io_error(name_, "read failed");
    }
    if (!fill()) break;
  }
  position_ += done;
  return done;
}

void InputStream::read_exact(void* destination, std::size_t size, const std::string& what) {
  if (read_some(destination, size) != size)
    throw_bad_input(name_, "truncated: the data ends inside " + what);
}

bool InputStream::read_line(std::string& line, std::size_t max_length, const std::string& what) {
  line.clear();
  for (;;) {
    if (buffer_begin_ >= buffer_end_ && !fill()) {
      if (line.empty()) return false;
      throw_bad_input(name_, "truncated: the data ends inside " + what);
    }
    const auto* begin = buffer_.get() + buffer_begin_;
    const auto* newline =
        static_cast<const unsigned char*>(std::memchr(begin, '\n', buffer_end_ - buffer_begin_));
    const std::size_t take =
        newline ? static_cast<std::size_t>(newline - begin) : buffer_end_ - buffer_begin_;
    if (line.size() + take > max_length)
      throw_bad_input(name_, what + " is longer than " + std::to_string(max_length) + " bytes");
    line.append(reinterpret_cast<const char*>(begin), take);
    buffer_begin_ += take;
    position_ += take;
    if (newline) {
      ++buffer_begin_;
      ++position_;
      return true;
    }
  }
}

bool InputStream::at_end() {
  return buffer_begin_ >= buffer_end_ && !fill();
}

std::optional<std::uint64_t> InputStream::remaining() const {
  if (!total_size_) return std::nullopt;
  return *total_size_ >= position_ ? *total_size_ - position_ : 0;
}

OutputStream::OutputStream(int fd, std::string name)
    : fd_(fd), name_(std::move(name)), buffer_(new unsigned char[output_buffer_size]) {}

void OutputStream::write_all(const unsigned char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t put = ::write(fd_, data, size);
    if (put < 0) {
      if (errno == EINTR) continue;
      throw_io_error(name_, "write failed");
    }
    data += put;
    size -= static_cast<std::size_t>(put);
  }
}

void OutputStream::write(const void* data, std::size_t size) {
  if (size == 0) return;  // data may be null (an empty vector's)
  const auto* bytes = static_cast<const unsigned char*>(data);
  if (buffer_used_ + size <= output_buffer_size) {
    std::memcpy(buffer_.get() + buffer_used_, bytes, size);
    buffer_used_ += size;
    return;
  }
  flush();
  if (size >= output_buffer_size) {
    write_all(bytes, size);
  } else {
    std::memcpy(buffer_.get(), bytes, size);
    buffer_used_ = size;
  }
}

void OutputStream::flush() {
  write_all(buffer_.get(), buffer_used_);
  buffer_used_ = 0;
}

}  // namespace shellspline
