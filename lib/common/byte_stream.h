#pragma once
/// \file
/// Buffered binary streams over file descriptors: the frame-stack reader and writer sit on these.
/// They are faster than iostreams for multi-megabyte frames and say where they failed.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace shellspline {

/// Reads bytes from a file or stdin ("-"), with a known remaining size when the input is a
/// regular file (so a header's counts can be checked against the data before allocating).
class InputStream {
 public:
  /// \throw Error (exit 1) when the file cannot be opened; (exit 2) when stdin is a terminal.
  explicit InputStream(const std::string& path);
  ~InputStream();
  InputStream(const InputStream&) = delete;
  InputStream& operator=(const InputStream&) = delete;

  /// The name used in messages: the path, or "stdin".
  const std::string& name() const { return name_; }

  /// Reads exactly `size` bytes.
  /// \throw Error (exit 3) naming `what` when the data ends first.
  void read_exact(void* destination, std::size_t size, const std::string& what);

  /// Reads up to `size` bytes; returns how many were read (0 only at the end of the data).
  std::size_t read_some(void* destination, std::size_t size);

  /// Reads one line (without its '\n') into `line`. Returns false at the end of the data.
  /// \throw Error (exit 3) naming `what` when a line is longer than `max_length` or the data
  /// ends inside a line.
  bool read_line(std::string& line, std::size_t max_length, const std::string& what);

  /// True when no byte is left.
  bool at_end();

  /// Bytes consumed so far.
  std::uint64_t position() const { return position_; }

  /// Bytes left, when the input is a regular file; empty for pipes.
  std::optional<std::uint64_t> remaining() const;

 private:
  bool fill();

  std::string name_;
  int fd_ = -1;
  bool owns_fd_ = false;
  std::optional<std::uint64_t> total_size_;
  std::uint64_t position_ = 0;
  std::unique_ptr<unsigned char[]> buffer_;  // not zero-filled: opening a stream is cheap
  std::size_t buffer_begin_ = 0;
  std::size_t buffer_end_ = 0;
};

/// Writes bytes to a file descriptor through a buffer.
class OutputStream {
 public:
  OutputStream(int fd, std::string name);
  ~OutputStream() = default;
  OutputStream(const OutputStream&) = delete;
  OutputStream& operator=(const OutputStream&) = delete;

  const std::string& name() const { return name_; }
  /// \throw Error (exit 1) on a write failure.
  void write(const void* data, std::size_t size);
  void write(const std::string& text) { write(text.data(), text.size()); }
  /// \throw Error (exit 1) on a write failure.
  void flush();

 private:
  void write_all(const unsigned char* data, std::size_t size);

  int fd_;
  std::string name_;
  std::unique_ptr<unsigned char[]> buffer_;
  std::size_t buffer_used_ = 0;
};

}  // namespace shellspline
