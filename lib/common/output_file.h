#pragma once
/// \file
/// Outputs that never leave a partial file behind: a named file is written to a temporary
/// beside it and renamed into place on commit(); stdout, and a named device or FIFO (e.g.
/// `-o /dev/null`), are streamed (and a shell's `> out` is removed again by StdoutGuard when
/// the tool fails).

#include <memory>
#include <string>

#include "common/byte_stream.h"

namespace shellspline {

/// A path in the same folder as `final_path`, with the same extension, that becomes
/// `final_path` on commit() and is removed otherwise.
class TemporaryPath {
 public:
  /// \throw Error (exit 1) when the folder is not writable, or `final_path` is a device, FIFO
  /// or socket.
  explicit TemporaryPath(std::string final_path);
  ~TemporaryPath();
  TemporaryPath(const TemporaryPath&) = delete;
  TemporaryPath& operator=(const TemporaryPath&) = delete;

  const std::string& path() const { return temporary_path_; }
  const std::string& final_path() const { return final_path_; }
  /// Renames the temporary file into place. \throw Error (exit 1) on failure.
  void commit();

 private:
  std::string final_path_;
  std::string temporary_path_;
  bool committed_ = false;
};

/// A binary or text output: a file ("path") or stdout ("-").
class OutputFile {
 public:
  /// \param binary refuse to write to a terminal
  /// \throw Error (exit 2) for binary output to a terminal, (exit 1) when it cannot be created.
  OutputFile(const std::string& path, bool binary);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  OutputStream& stream() { return *stream_; }
  const std::string& name() const { return stream_->name(); }
  /// Flushes and puts the output in place; before this, a destroyed OutputFile leaves nothing.
  void commit();

 private:
  std::unique_ptr<TemporaryPath> temporary_;
  int fd_ = -1;
  std::unique_ptr<OutputStream> stream_;
};

/// Remembers whether stdout is a regular file that was empty when the tool started (a shell
/// redirection `> out`), so that a failed run can remove it instead of leaving a partial file.
class StdoutGuard {
 public:
  /// \param stdout_is_output false when the tool writes its output elsewhere (-o FILE): its
  ///        stdout file is then a log and stays
  explicit StdoutGuard(bool stdout_is_output);
  /// Truncates and removes that file, if there is one.
  void remove_output();

 private:
  std::string path_;
};

}  // namespace shellspline
