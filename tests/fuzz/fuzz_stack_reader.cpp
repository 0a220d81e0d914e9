// libFuzzer target for the frame-stack reader. Every input is read as a regular file (where
// counts are checked against the file size) and, when small, through a pipe (where they cannot
// be). A rejection must be a shellspline::Error with exit code 3; anything else (another
// exception, a crash, a sanitizer report, a huge allocation, a hang) is a bug. An accepted
// stack must write back and read back unchanged.

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "common/byte_stream.h"
#include "common/error.h"
#include "stack/frame_stack.h"

using namespace shellspline;

namespace {

[[noreturn]] void bug(const char* what) {
  std::fprintf(stderr, "fuzz_stack_reader: %s\n", what);
  std::abort();
}

/// A memory-backed file holding `bytes`, as a path a reader can open.
class MemoryFile {
 public:
  MemoryFile() : fd_(memfd_create("fuzz-stack", 0)) {
    if (fd_ < 0) bug("memfd_create failed");
  }
  ~MemoryFile() { ::close(fd_); }
  MemoryFile(const MemoryFile&) = delete;
  MemoryFile& operator=(const MemoryFile&) = delete;

  void assign(const std::uint8_t* data, std::size_t size) {
    if (ftruncate(fd_, 0) != 0) bug("ftruncate failed");
    std::size_t done = 0;
    while (done < size) {
      const ssize_t put = pwrite(fd_, data + done, size - done, static_cast<off_t>(done));
      if (put <= 0) bug("pwrite failed");
      done += static_cast<std::size_t>(put);
    }
  }
  int fd() const { return fd_; }
  std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }

 private:
  int fd_;
};

struct Stack {
  stack::Header header;
  std::vector<stack::Frame> frames;
};

/// Reads the whole stack; false when it was rejected (as it should be: exit code 3).
bool read_stack(const std::string& path, Stack& out) {
  try {
    stack::Reader reader(path);
    out.header = reader.header();
    out.frames.clear();
    stack::Frame frame;
    while (reader.next(frame)) out.frames.push_back(frame);
    return true;
  } catch (const Error& error) {
    if (error.code() != ExitCode::bad_input) bug(error.what());
    return false;
  } catch (const std::exception& error) {
    bug(error.what());
  }
}

bool same_frames(const stack::Frame& a, const stack::Frame& b) {
  if (a.positions != b.positions || a.lengths != b.lengths || a.angles != b.angles ||
      a.areas != b.areas || a.other.size() != b.other.size())
    return false;
  for (std::size_t i = 0; i < a.other.size(); ++i)
    if (a.other[i].tag != b.other[i].tag || a.other[i].values != b.other[i].values) return false;
  return true;
}

/// Writes an accepted stack and reads it back: the same header and frames must come out.
void check_round_trip(const Stack& stack) {
  static MemoryFile written;
  if (ftruncate(written.fd(), 0) != 0 || lseek(written.fd(), 0, SEEK_SET) != 0) bug("reset failed");
  try {
    OutputStream out(written.fd(), "written");
    stack::Writer writer(out, stack.header);
    for (const stack::Frame& frame : stack.frames) writer.write(frame);
    writer.finish();
  } catch (const std::exception& error) {
    bug((std::string("an accepted stack cannot be written: ") + error.what()).c_str());
  }
  Stack again;
  if (!read_stack(written.path(), again)) bug("a written stack is rejected");
  const stack::Header& a = stack.header;
  const stack::Header& b = again.header;
  std::vector<std::string> stages = b.stages;
  stages.pop_back();  // the writer's own stage
  if (a.kind != b.kind || a.vertex_count != b.vertex_count || a.edge_count != b.edge_count ||
      a.faces != b.faces || a.fixed != b.fixed || a.period != b.period || a.params != b.params ||
      a.extra != b.extra || a.stages != stages || a.frames.size() != b.frames.size())
    bug("the header changed in a round trip");
  for (std::size_t i = 0; i < a.frames.size(); ++i)
    if (a.frames[i].time != b.frames[i].time || a.frames[i].key != b.frames[i].key ||
        !same_frames(stack.frames[i], again.frames[i]))
      bug("a frame changed in a round trip");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static MemoryFile file;
  file.assign(data, size);
  Stack from_file;
  const bool accepted = read_stack(file.path(), from_file);

  // The same bytes through a pipe (which holds 64 KiB without a reader).
  if (size <= 60000) {
    int ends[2];
    if (pipe(ends) != 0) bug("pipe failed");
    if (size > 0 && write(ends[1], data, size) != static_cast<ssize_t>(size)) bug("write failed");
    ::close(ends[1]);
    Stack from_pipe;
    const bool pipe_accepted = read_stack("/proc/self/fd/" + std::to_string(ends[0]), from_pipe);
    ::close(ends[0]);
    if (pipe_accepted != accepted) bug("file and pipe readers disagree");
  }
  if (accepted) check_round_trip(from_file);
  return 0;
}
