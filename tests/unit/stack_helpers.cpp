#include "stack_helpers.h"

#include <fcntl.h>
#include <unistd.h>
#include <xxhash.h>
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/byte_stream.h"

namespace shellspline::test {

TemporaryFolder::TemporaryFolder() {
  const char* base = std::getenv("TMPDIR");
  std::string pattern = std::string(base && *base ? base : "/tmp") + "/shellspline-test-XXXXXX";
  if (!mkdtemp(pattern.data())) throw std::runtime_error("cannot create a temporary folder");
  folder_ = pattern;
}

TemporaryFolder::~TemporaryFolder() {
  std::error_code ignored;
  std::filesystem::remove_all(folder_, ignored);
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void write_stack(const std::string& path, const stack::Header& header,
                 const std::vector<stack::Frame>& frames) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  REQUIRE(fd >= 0);
  try {
    OutputStream out(fd, path);
    stack::Writer writer(out, header);
    for (const stack::Frame& frame : frames) writer.write(frame);
    writer.finish();
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
}

std::vector<stack::Frame> read_stack(const std::string& path, stack::Header* header) {
  stack::Reader reader(path);
  if (header) *header = reader.header();
  return stack::read_all_frames(reader);
}

std::string rejection(const std::string& path) {
  try {
    stack::Reader reader(path);
    stack::Frame frame;
    while (reader.next(frame)) {
    }
  } catch (const Error& error) {
    INFO(error.what());
    CHECK(error.code() == ExitCode::bad_input);
    return error.what();
  }
  return "";
}

std::string rejection_of_bytes(const std::string& bytes, const TemporaryFolder& folder) {
  const std::string file = folder.path("input.fs");
  write_bytes(file, bytes);
  const std::string from_file = rejection(file);
  if (bytes.size() <= 60000) {
    const std::string pipe = pipe_with(bytes);
    const std::string from_pipe = rejection(pipe);
    close_pipe(pipe);
    // The same problem is found; only the counts-against-file-size check is file-only.
    CHECK(from_pipe.empty() == from_file.empty());
  }
  return from_file;
}

std::string pipe_with(const std::string& bytes) {
  int ends[2];
  REQUIRE(::pipe(ends) == 0);
  REQUIRE(bytes.size() <= 60000);
  REQUIRE(::write(ends[1], bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size()));
  ::close(ends[1]);
  return "/dev/fd/" + std::to_string(ends[0]);
}

void close_pipe(const std::string& path) {
  ::close(std::stoi(path.substr(8)));
}

std::uint64_t xxh3(const std::string& bytes) {
  return XXH3_64bits(bytes.data(), bytes.size());
}

std::string header_bytes(const std::string& text, const std::vector<std::uint32_t>& faces,
                         const std::vector<std::uint32_t>& fixed, std::uint64_t checksum_offset) {
  std::string out = text;
  out += "CONN";
  put(out, std::uint64_t{faces.size() / 3});
  for (const std::uint32_t index : faces) put(out, index);
  out += "FIXD";
  put(out, std::uint64_t{fixed.size()});
  for (const std::uint32_t index : fixed) put(out, index);
  put(out, xxh3(out) + checksum_offset);
  return out;
}

std::string frame_bytes(std::uint64_t index, const std::vector<RawBlock>& blocks,
                        std::uint64_t checksum_offset) {
  std::string out = "FRAM";
  put(out, index);
  put(out, static_cast<std::uint32_t>(blocks.size()));
  for (const auto& [tag, values] : blocks) {
    out += tag;
    put(out, std::uint64_t{values.size()});
    for (const double value : values) put(out, value);
  }
  put(out, xxh3(out) + checksum_offset);
  return out;
}

std::string end_bytes(std::uint64_t count, std::uint64_t checksum_offset) {
  std::string out = "ENDS";
  put(out, count);
  put(out, xxh3(out) + checksum_offset);
  return out;
}

std::string tetrahedron_header_text() {
  return "shellstack 1.0\nkind positions\nvertices 4\nfaces 4\nedges 6\nfixed 0\nframes 2\n"
         "frame 0 key\nframe 1\n";
}

std::vector<std::uint32_t> tetrahedron_faces() {
  return {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
}

std::vector<double> tetrahedron_positions(double scale) {
  std::vector<double> positions = {1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1};
  for (double& value : positions) value *= scale;
  return positions;
}

std::string tetrahedron_stack_bytes(const std::string& extra_text) {
  return header_bytes(tetrahedron_header_text() + extra_text + "end\n", tetrahedron_faces(), {}) +
         frame_bytes(0, {{"POSI", tetrahedron_positions(1.0)}}) +
         frame_bytes(1, {{"POSI", tetrahedron_positions(2.0)}}) + end_bytes(2);
}

}  // namespace shellspline::test
