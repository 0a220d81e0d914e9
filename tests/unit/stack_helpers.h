#pragma once
// Helpers for tests of the frame-stack format: temporary folders, files as bytes, stacks
// written through the library, and stacks built byte by byte from docs/frame-stack.md (so
// that corrupted records can carry valid checksums).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/error.h"
#include "stack/frame_stack.h"

namespace shellspline::test {

/// A fresh folder under $TMPDIR (or /tmp), removed with everything in it on destruction.
class TemporaryFolder {
 public:
  TemporaryFolder();
  ~TemporaryFolder();
  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;
  /// The path of `name` inside the folder.
  std::string path(const std::string& name) const { return folder_ + "/" + name; }

 private:
  std::string folder_;
};

std::string read_bytes(const std::string& path);
void write_bytes(const std::string& path, const std::string& bytes);

/// Writes a stack through stack::Writer.
void write_stack(const std::string& path, const stack::Header& header,
                 const std::vector<stack::Frame>& frames);

/// Reads every frame of the stack at `path`.
std::vector<stack::Frame> read_stack(const std::string& path, stack::Header* header = nullptr);

/// Reads the whole stack at `path` and returns the message of the Error that rejected it, or
/// "" when it was accepted. Any rejection other than exit code 3 fails the test.
std::string rejection(const std::string& path);

/// The same for a stack given as bytes, read from a file and from a pipe (both must agree up
/// to the file name): returns the message of the file reading.
std::string rejection_of_bytes(const std::string& bytes, const TemporaryFolder& folder);

/// A pipe holding `bytes` (at most 64 KiB) with its write end closed; a reader opens the
/// returned "/dev/fd/N" path. The descriptor is closed by close_pipe().
std::string pipe_with(const std::string& bytes);
void close_pipe(const std::string& path);

/// Byte-level builders following docs/frame-stack.md.
std::uint64_t xxh3(const std::string& bytes);
template <typename T>
void put(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}
/// Header text (ending in "end\n"), CONN, FIXD and the header checksum (+ checksum_offset).
std::string header_bytes(const std::string& text, const std::vector<std::uint32_t>& faces,
                         const std::vector<std::uint32_t>& fixed,
                         std::uint64_t checksum_offset = 0);
/// One frame record; blocks are (tag, values).
using RawBlock = std::pair<std::string, std::vector<double>>;
std::string frame_bytes(std::uint64_t index, const std::vector<RawBlock>& blocks,
                        std::uint64_t checksum_offset = 0);
std::string end_bytes(std::uint64_t count, std::uint64_t checksum_offset = 0);

/// A small valid positions stack: the regular tetrahedron (4 vertices, 4 faces, 6 edges) with
/// two frames at times 0 (key) and 1, as bytes; `extra_text` lines go before "end".
std::string tetrahedron_stack_bytes(const std::string& extra_text = "");
/// Its text header without "end\n".
std::string tetrahedron_header_text();
std::vector<std::uint32_t> tetrahedron_faces();
std::vector<double> tetrahedron_positions(double scale = 1.0);

}  // namespace shellspline::test
