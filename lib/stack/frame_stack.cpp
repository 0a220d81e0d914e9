#include "stack/frame_stack.h"

#include <unistd.h>
#include <xxhash.h>
#if defined(__x86_64__)
#define XXH_DISPATCH_DISABLE_REPLACE
#include <xxh_x86dispatch.h>
#endif

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>
#include <sstream>

#include "common/error.h"
#include "common/invocation.h"
#include "mesh/topology.h"
#include "shellspline/version.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the frame-stack code assumes a little-endian host");

namespace shellspline::stack {
namespace {

constexpr std::size_t max_line_length = std::size_t{1} << 20;
constexpr std::size_t max_header_text = std::size_t{64} << 20;
constexpr std::uint32_t max_blocks = 64;
/// Sides (3 per face) are numbered with u32 in the topology.
constexpr std::uint64_t max_faces = (std::uint64_t{mesh::no_index} - 1) / 3;
constexpr std::uint64_t max_unknown_block_values = std::uint64_t{1} << 28;
constexpr std::size_t initial_read_chunk_bytes = std::size_t{1} << 20;
constexpr Tag tag_connectivity = {'C', 'O', 'N', 'N'};
constexpr Tag tag_fixed = {'F', 'I', 'X', 'D'};
constexpr Tag tag_frame = {'F', 'R', 'A', 'M'};
constexpr Tag tag_end = {'E', 'N', 'D', 'S'};

std::string tag_text(const Tag& tag) {
  std::string text;
  for (const char c : tag) {
    if (c >= 0x20 && c < 0x7f) {
      text += c;
    } else {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", static_cast<unsigned char>(c));
      text += escaped;
    }
  }
  return text;
}

std::uint64_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page_size <= 0) return std::uint64_t{1} << 40;
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page_size);
}

/// XXH3-64's streaming update. On x86-64 through libxxhash's dispatcher, which picks the AVX2
/// loop where the processor has it: the same hash, twice as fast as the SSE2 loop that the
/// plain entry point runs.
void update_xxh3(XXH3_state_t* state, const void* data, std::size_t size) {
#if defined(__x86_64__)
  XXH3_64bits_update_dispatch(state, data, size);
#else
  XXH3_64bits_update(state, data, size);
#endif
}

/// XXH3-64 over a sequence of byte ranges.
class Hasher {
 public:
  Hasher() : state_(XXH3_createState()) {
    if (!state_) throw std::bad_alloc();
    XXH3_64bits_reset(state_);
  }
  ~Hasher() { XXH3_freeState(state_); }
  Hasher(const Hasher&) = delete;
  Hasher& operator=(const Hasher&) = delete;
  void reset() { XXH3_64bits_reset(state_); }
  void update(const void* data, std::size_t size) { update_xxh3(state_, data, size); }
  std::uint64_t digest() const { return XXH3_64bits_digest(state_); }

 private:
  XXH3_state_t* state_;
};

/// Reads from an InputStream while hashing what it reads.
class HashingReader {
 public:
  HashingReader(InputStream& input, Hasher& hasher) : input_(input), hasher_(hasher) {}

  void read(void* destination, std::size_t size, const std::string& what) {
    input_.read_exact(destination, size, what);
    hasher_.update(destination, size);
  }
  template <typename T>
  T value(const std::string& what) {
    T result;
    read(&result, sizeof result, what);
    return result;
  }
  Tag tag(const std::string& what) {
    Tag result;
    read(result.data(), result.size(), what);
    return result;
  }
  /// Reads `count` values into `out`. On a regular file the count is checked against the bytes
  /// left before anything is allocated; on a pipe `out` grows geometrically with the data
  /// actually received, so a lying count ends in a truncation error, not a huge allocation.
  /// Storage of the right size is reused without being cleared.
  template <typename T>
  void array(std::vector<T>& out, std::uint64_t count, const std::string& what) {
    const auto left = input_.remaining();
    if (left && count > *left / sizeof(T))
      throw_bad_input(input_.name(), "truncated or corrupt: " + what + ": " +
                                         std::to_string(count) + " values do not fit the " +
                                         std::to_string(*left) + " bytes left in the file");
    if (count > physical_memory_bytes() / sizeof(T))
      throw_bad_input(input_.name(),
                      what + ": " + std::to_string(count) + " values do not fit in memory");
    if (left || out.size() == count) {
      if (out.size() != count) {
        out.clear();
        out.resize(static_cast<std::size_t>(count));
      }
      read(out.data(), out.size() * sizeof(T), what);
      return;
    }
    out.clear();
    const std::uint64_t first_chunk = initial_read_chunk_bytes / sizeof(T);
    for (std::uint64_t done = 0; done < count;) {
      const std::uint64_t take = std::min(count - done, std::max(first_chunk, done));
      out.resize(static_cast<std::size_t>(done + take));
      read(out.data() + done, static_cast<std::size_t>(take) * sizeof(T), what);
      done += take;
    }
  }

 private:
  InputStream& input_;
  Hasher& hasher_;
};

std::vector<std::string> split_words(const std::string& line) {
  std::vector<std::string> words;
  std::size_t position = 0;
  while (position < line.size()) {
    const std::size_t begin = line.find_first_not_of(' ', position);
    if (begin == std::string::npos) break;
    const std::size_t end = std::min(line.find(' ', begin), line.size());
    words.push_back(line.substr(begin, end - begin));
    position = end;
  }
  return words;
}

std::uint64_t parse_count(const std::string& text, const std::string& where) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || text.size() > 19)
    throw_bad_input(where, "'" + text + "' is not a count");
  return std::strtoull(text.c_str(), nullptr, 10);
}

std::int64_t parse_integer(const std::string& text, const std::string& where) {
  const bool negative = !text.empty() && text[0] == '-';
  const std::uint64_t magnitude = parse_count(negative ? text.substr(1) : text, where);
  if (magnitude > static_cast<std::uint64_t>(INT64_MAX))
    throw_bad_input(where, "'" + text + "' is out of range");
  return negative ? -static_cast<std::int64_t>(magnitude) : static_cast<std::int64_t>(magnitude);
}

double parse_real(const std::string& text, const std::string& where) {
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(value))
    throw_bad_input(where, "'" + text + "' is not a finite number");
  return value;
}

std::string format_real(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

/// Index of the first of `count` values that is not finite, or count. The exponent bits are
/// tested in bulk (a loop the compiler vectorises) before the first offender is looked for:
/// adding 1 to the exponent field carries into the sign bit only when the field is all ones.
std::size_t first_non_finite(const double* values, std::size_t count) {
  constexpr std::uint64_t exponent = 0x7ff0000000000000ULL;
  constexpr std::uint64_t exponent_one = 0x0010000000000000ULL;
  std::uint64_t carries = 0;
  for (std::size_t i = 0; i < count; ++i) {
    std::uint64_t bits;
    std::memcpy(&bits, &values[i], sizeof bits);
    carries |= (bits & exponent) + exponent_one;
  }
  if ((carries >> 63) == 0) return count;
  std::size_t i = 0;
  while (std::isfinite(values[i])) ++i;
  return i;
}

std::size_t first_non_finite(const std::vector<double>& values) {
  return first_non_finite(values.data(), values.size());
}

void check_finite(const std::vector<double>& values, const std::string& where) {
  const std::size_t bad = first_non_finite(values);
  if (bad < values.size())
    throw_bad_input(where, "value " + std::to_string(bad) + " is not finite");
}

std::string header_text(const Header& header) {
  std::string text;
  text += "shellstack " + std::to_string(frame_stack_version_major) + "." +
          std::to_string(frame_stack_version_minor) + "\n";
  text += "kind " + to_string(header.kind) + "\n";
  text += "vertices " + std::to_string(header.vertex_count) + "\n";
  text += "faces " + std::to_string(header.face_count()) + "\n";
  text += "edges " + std::to_string(header.edge_count) + "\n";
  text += "fixed " + std::to_string(header.fixed.size()) + "\n";
  if (header.period) text += "period " + std::to_string(*header.period) + "\n";
  for (const auto& [name, value] : header.params)
    text += "param " + name + " " + format_real(value) + "\n";
  for (const std::string& line : header.extra) text += line + "\n";
  text += "frames " + std::to_string(header.frames.size()) + "\n";
  for (const FrameTime& frame : header.frames)
    text += "frame " + std::to_string(frame.time) + (frame.key ? " key\n" : "\n");
  for (const std::string& stage : header.stages) text += "stage " + stage + "\n";
  text += "end\n";
  return text;
}

/// Expected value count of a known block, or 0 for unknown tags.
std::uint64_t expected_block_size(const Header& header, const Tag& tag) {
  if (tag == tag_positions) return 3 * header.vertex_count;
  if (tag == tag_lengths || tag == tag_angles) return header.edge_count;
  if (tag == tag_areas) return header.face_count();
  return 0;
}

/// Keys with a meaning in this format version; metadata lines cannot use them.
bool is_reserved_key(const std::string& key) {
  for (const char* reserved : {"kind", "vertices", "faces", "edges", "fixed", "period", "param",
                               "frames", "frame", "stage", "end"})
    if (key == reserved) return true;
  return false;
}

bool is_lowercase_key(const std::string& word) {
  if (word.empty() || word[0] < 'a' || word[0] > 'z') return false;
  return word.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789-_.") == std::string::npos;
}

}  // namespace

std::string to_string(Kind kind) {
  return kind == Kind::positions ? "positions" : "lta";
}

std::optional<double> Header::param(const std::string& name) const {
  for (const auto& [key, value] : params)
    if (key == name) return value;
  return std::nullopt;
}

void Header::set_param(const std::string& name, double value) {
  for (auto& [key, stored] : params)
    if (key == name) {
      stored = value;
      return;
    }
  params.emplace_back(name, value);
}

std::optional<std::size_t> Header::frame_at(std::int64_t time) const {
  const auto found =
      std::lower_bound(frames.begin(), frames.end(), time,
                       [](const FrameTime& frame, std::int64_t t) { return frame.time < t; });
  if (found == frames.end() || found->time != time) return std::nullopt;
  return static_cast<std::size_t>(found - frames.begin());
}

std::size_t Header::keyframe_count() const {
  return static_cast<std::size_t>(
      std::count_if(frames.begin(), frames.end(), [](const FrameTime& f) { return f.key; }));
}

void Frame::clear() {
  positions.clear();
  lengths.clear();
  angles.clear();
  areas.clear();
  other.clear();
}

void validate_header(const Header& header, const std::string& where) {
  // Step 1: the mesh.
  if (header.faces.size() % 3 != 0)
    throw_bad_input(where, "faces: index count not a multiple of 3");
  if (header.faces.empty()) throw_bad_input(where, "faces: a stack needs at least one face");
  if (header.face_count() > max_faces) throw_bad_input(where, "faces: too many");
  if (header.vertex_count >= mesh::no_index) throw_bad_input(where, "vertices: too many");
  for (std::size_t i = 0; i < header.faces.size(); ++i)
    if (header.faces[i] >= header.vertex_count)
      throw_bad_input(where, "face " + std::to_string(i / 3) + " has vertex index " +
                                 std::to_string(header.faces[i]) + " but the mesh has " +
                                 std::to_string(header.vertex_count) + " vertices");
  for (std::size_t i = 0; i < header.fixed.size(); ++i) {
    if (header.fixed[i] >= header.vertex_count)
      throw_bad_input(where,
                      "fixed: vertex " + std::to_string(header.fixed[i]) + " is out of range");
    if (i > 0 && header.fixed[i] <= header.fixed[i - 1])
      throw_bad_input(where, "fixed: indices are not strictly increasing");
  }

  // Step 2: the time grid.
  for (std::size_t i = 1; i < header.frames.size(); ++i)
    if (header.frames[i].time <= header.frames[i - 1].time)
      throw_bad_input(where, "frame " + std::to_string(i) + ": time " +
                                 std::to_string(header.frames[i].time) +
                                 " is not after the previous frame's time " +
                                 std::to_string(header.frames[i - 1].time));
  if (header.period) {
    if (*header.period <= 0) throw_bad_input(where, "period: must be positive");
    for (const FrameTime& frame : header.frames)
      if (frame.time < 0 || frame.time >= *header.period)
        throw_bad_input(where, "frame time " + std::to_string(frame.time) +
                                   " is outside the period 0.." +
                                   std::to_string(*header.period - 1));
  }

  // Step 3: text that must survive a write and a read unchanged.
  for (std::size_t i = 0; i < header.params.size(); ++i) {
    const auto& [name, value] = header.params[i];
    if (!is_lowercase_key(name)) throw_bad_input(where, "param: bad name '" + name + "'");
    if (!std::isfinite(value)) throw_bad_input(where, "param " + name + ": not finite");
    for (std::size_t j = 0; j < i; ++j)
      if (header.params[j].first == name) throw_bad_input(where, "param " + name + ": repeated");
  }
  for (const std::string& line : header.extra) {
    const std::string key = line.substr(0, line.find(' '));
    if (line.find('\n') != std::string::npos || line.size() > max_line_length ||
        !is_lowercase_key(key) || is_reserved_key(key))
      throw_bad_input(where, "metadata line '" + line.substr(0, 80) + "' is malformed");
  }
  for (const std::string& stage : header.stages)
    if (stage.find('\n') != std::string::npos ||
        stage.find_first_not_of(' ') == std::string::npos || stage.size() + 6 > max_line_length)
      throw_bad_input(where, "stage line '" + stage.substr(0, 80) + "' is malformed");
}

Reader::Reader(const std::string& path) : Reader(path, nullptr) {}

Reader::Reader(const std::string& path, const std::function<void(const Header&)>& on_header)
    : input_(std::make_unique<InputStream>(path)) {
  read_header(on_header);
}

Reader::~Reader() = default;

const std::string& Reader::name() const {
  return input_->name();
}

void Reader::read_header(const std::function<void(const Header&)>& on_header) {
  const std::string& file = input_->name();
  Hasher hasher;
  std::string line;
  std::size_t line_number = 0;
  std::size_t text_size = 0;
  const auto next_line = [&]() -> bool {
    if (!input_->read_line(line, max_line_length,
                           "the header (line " + std::to_string(line_number + 1) + ")"))
      return false;
    ++line_number;
    text_size += line.size() + 1;
    if (text_size > max_header_text)
      throw_bad_input(file,
                      "header text is larger than " + std::to_string(max_header_text) + " bytes");
    hasher.update(line.data(), line.size());
    hasher.update("\n", 1);
    return true;
  };
  const auto at_line = [&]() { return file + ": header line " + std::to_string(line_number); };

  // Magic word and version.
  if (!next_line()) throw_bad_input(file, "empty input: not a frame stack");
  const std::string magic = "shellstack ";
  if (line.compare(0, magic.size(), magic) != 0)
    throw_bad_input(file, "not a frame stack (bad magic: expected 'shellstack MAJOR.MINOR')");
  const std::string version = line.substr(magic.size());
  const std::size_t dot = version.find('.');
  if (dot == std::string::npos) throw_bad_input(file, "bad format version '" + version + "'");
  const std::uint64_t major = parse_count(version.substr(0, dot), file + ": format version");
  parse_count(version.substr(dot + 1), file + ": format version");
  if (major != static_cast<std::uint64_t>(frame_stack_version_major))
    throw_bad_input(file, "unsupported format version " + version + " (this build reads " +
                              std::to_string(frame_stack_version_major) + ".x)");

  // Key-value lines up to "end".
  std::set<std::string> seen;
  std::optional<std::uint64_t> frame_count, face_count, fixed_count;
  bool have_kind = false, have_vertices = false, have_edges = false, ended = false;
  while (next_line()) {
    if (line.empty() || line[0] == ' ') throw_bad_input(at_line(), "malformed line");
    const std::vector<std::string> words = split_words(line);
    const std::string& key = words[0];
    const auto require_values = [&](std::size_t count) {
      if (words.size() != count + 1)
        throw_bad_input(at_line(), "'" + key + "' takes " + std::to_string(count) + " value(s)");
    };
    const auto once = [&]() {
      if (!seen.insert(key).second) throw_bad_input(at_line(), "'" + key + "' is repeated");
    };
    if (key == "end") {
      require_values(0);
      ended = true;
      break;
    }
    if (key == "kind") {
      once();
      require_values(1);
      if (words[1] == "positions") {
        header_.kind = Kind::positions;
      } else if (words[1] == "lta") {
        header_.kind = Kind::lta;
      } else {
        throw_bad_input(at_line(), "unknown kind '" + words[1] + "'");
      }
      have_kind = true;
    } else if (key == "vertices") {
      once();
      require_values(1);
      header_.vertex_count = parse_count(words[1], at_line());
      have_vertices = true;
    } else if (key == "faces") {
      once();
      require_values(1);
      face_count = parse_count(words[1], at_line());
    } else if (key == "edges") {
      once();
      require_values(1);
      header_.edge_count = parse_count(words[1], at_line());
      have_edges = true;
    } else if (key == "fixed") {
      once();
      require_values(1);
      fixed_count = parse_count(words[1], at_line());
    } else if (key == "period") {
      once();
      require_values(1);
      header_.period = parse_integer(words[1], at_line());
    } else if (key == "param") {
      require_values(2);
      if (header_.param(words[1]))
        throw_bad_input(at_line(), "param '" + words[1] + "' is repeated");
      header_.params.emplace_back(words[1], parse_real(words[2], at_line()));
    } else if (key == "frames") {
      once();
      require_values(1);
      frame_count = parse_count(words[1], at_line());
    } else if (key == "frame") {
      if (!frame_count) throw_bad_input(at_line(), "'frame' before 'frames'");
      if (words.size() < 2 || words.size() > 3 || (words.size() == 3 && words[2] != "key"))
        throw_bad_input(at_line(), "expected 'frame TIME [key]'");
      if (header_.frames.size() >= *frame_count)
        throw_bad_input(at_line(),
                        "more 'frame' lines than 'frames " + std::to_string(*frame_count) + "'");
      header_.frames.push_back({parse_integer(words[1], at_line()), words.size() == 3});
    } else if (key == "stage") {
      if (words.size() < 2) throw_bad_input(at_line(), "'stage' takes the tool's command line");
      header_.stages.push_back(line.substr(6));
    } else if (is_lowercase_key(key)) {
      header_.extra.push_back(line);
    } else {
      throw_bad_input(at_line(), "malformed line");
    }
  }
  if (!ended) throw_bad_input(file, "truncated: the data ends inside the header (no 'end' line)");
  if (!have_kind) throw_bad_input(file, "header: missing 'kind'");
  if (!have_vertices) throw_bad_input(file, "header: missing 'vertices'");
  if (!face_count) throw_bad_input(file, "header: missing 'faces'");
  if (!have_edges) throw_bad_input(file, "header: missing 'edges'");
  if (!fixed_count) throw_bad_input(file, "header: missing 'fixed'");
  if (!frame_count) throw_bad_input(file, "header: missing 'frames'");
  if (header_.frames.size() != *frame_count)
    throw_bad_input(file, "header: 'frames " + std::to_string(*frame_count) + "' but " +
                              std::to_string(header_.frames.size()) + " 'frame' lines");
  if (header_.vertex_count >= mesh::no_index)
    throw_bad_input(file, "header: vertices: " + std::to_string(header_.vertex_count) +
                              " is more than this build supports");
  if (*face_count > max_faces)
    throw_bad_input(file, "header: faces: " + std::to_string(*face_count) +
                              " is more than this build supports");
  if (*face_count == 0) throw_bad_input(file, "header: faces: a stack needs at least one face");
  if (header_.vertex_count > 3 * *face_count)
    throw_bad_input(file, "header: vertices: " + std::to_string(header_.vertex_count) +
                              " cannot all be in the " + std::to_string(*face_count) + " faces");

  // Binary sections.
  HashingReader reader(*input_, hasher);
  if (reader.tag("the connectivity section") != tag_connectivity)
    throw_bad_input(file, "connectivity section: bad tag (expected CONN)");
  const auto stored_faces = reader.value<std::uint64_t>("the connectivity section");
  if (stored_faces != *face_count)
    throw_bad_input(file, "connectivity section: " + std::to_string(stored_faces) +
                              " faces but the header says " + std::to_string(*face_count));
  reader.array(header_.faces, 3 * stored_faces, "connectivity section");
  if (reader.tag("the fixed-vertex section") != tag_fixed)
    throw_bad_input(file, "fixed-vertex section: bad tag (expected FIXD)");
  const auto stored_fixed = reader.value<std::uint64_t>("the fixed-vertex section");
  if (stored_fixed != *fixed_count)
    throw_bad_input(file, "fixed-vertex section: " + std::to_string(stored_fixed) +
                              " vertices but the header says " + std::to_string(*fixed_count));
  reader.array(header_.fixed, stored_fixed, "fixed-vertex section");
  const std::uint64_t computed = hasher.digest();
  std::uint64_t stored_checksum = 0;
  input_->read_exact(&stored_checksum, sizeof stored_checksum, "the header checksum");
  if (stored_checksum != computed)
    throw_bad_input(file, "header checksum mismatch (corrupted header)");

  // Consistency, including the connectivity itself.
  validate_header(header_, file + ": header");
  if (on_header) on_header(header_);
  topology_ = mesh::build_topology(header_.vertex_count, header_.faces, file + ": connectivity");
  if (topology_.edge_count() != header_.edge_count)
    throw_bad_input(file, "header: edges: " + std::to_string(header_.edge_count) +
                              " but the faces have " + std::to_string(topology_.edge_count()));
}

void Reader::require_kind(Kind kind) const {
  if (header_.kind != kind)
    throw_bad_input(name(), "this tool takes a '" + to_string(kind) + "' stack, not '" +
                                to_string(header_.kind) + "'");
}

bool Reader::next(Frame& frame) {
  if (finished_) return false;
  const std::string& file = input_->name();
  if (frames_read_ == header_.frames.size()) {
    read_end_record();
    finished_ = true;
    return false;
  }
  const std::string where = file + ": frame " + std::to_string(frames_read_);
  const std::string what = "frame " + std::to_string(frames_read_);
  Hasher hasher;
  HashingReader reader(*input_, hasher);
  const Tag record_tag = reader.tag(what);
  if (record_tag == tag_end)
    throw_bad_input(file, "truncated: the end record comes after " + std::to_string(frames_read_) +
                              " of " + std::to_string(header_.frames.size()) + " frames");
  if (record_tag != tag_frame)
    throw_bad_input(where, "bad record tag '" + tag_text(record_tag) + "'");
  const auto index = reader.value<std::uint64_t>(what);
  if (index != frames_read_)
    throw_bad_input(where, "record holds frame index " + std::to_string(index));
  const auto block_count = reader.value<std::uint32_t>(what);
  if (block_count > max_blocks)
    throw_bad_input(where, std::to_string(block_count) + " blocks (at most " +
                               std::to_string(max_blocks) + ")");
  // Known blocks reuse the frame's storage; the ones this record lacks are cleared after.
  std::vector<double>* const known[] = {&frame.positions, &frame.lengths, &frame.angles,
                                        &frame.areas};
  const Tag known_tags[] = {tag_positions, tag_lengths, tag_angles, tag_areas};
  bool known_seen[4] = {false, false, false, false};
  frame.other.clear();
  std::set<Tag> tags;
  for (std::uint32_t b = 0; b < block_count; ++b) {
    const Tag tag = reader.tag(what);
    const std::string block_where = where + ": block " + tag_text(tag);
    if (!tags.insert(tag).second) throw_bad_input(block_where, "repeated block");
    const auto count = reader.value<std::uint64_t>(what);
    std::vector<double>* values = nullptr;
    for (int k = 0; k < 4; ++k)
      if (tag == known_tags[k]) {
        values = known[k];
        known_seen[k] = true;
      }
    if (values) {
      const std::uint64_t expected = expected_block_size(header_, tag);
      if (count != expected)
        throw_bad_input(block_where,
                        std::to_string(count) + " values, expected " + std::to_string(expected));
    } else {
      if (count > max_unknown_block_values)
        throw_bad_input(block_where, std::to_string(count) + " values is too many");
      frame.other.push_back({tag, {}});
      values = &frame.other.back().values;
    }
    reader.array(*values, count, what + " block " + tag_text(tag));
  }
  for (int k = 0; k < 4; ++k)
    if (!known_seen[k]) known[k]->clear();
  const std::uint64_t computed = hasher.digest();
  std::uint64_t stored = 0;
  input_->read_exact(&stored, sizeof stored, what + " checksum");
  if (stored != computed) throw_bad_input(where, "checksum mismatch (corrupted frame)");
  last_frame_checksum_ = stored;

  // Blocks the kind needs, and finite values.
  const auto require = [&](const std::vector<double>& values, const char* name) {
    if (values.empty()) throw_bad_input(where, std::string("missing ") + name + " block");
  };
  if (header_.kind == Kind::positions) {
    require(frame.positions, "POSI");
  } else {
    require(frame.lengths, "LENG");
    require(frame.angles, "ANGL");
    require(frame.areas, "AREA");
  }
  check_finite(frame.positions, where + ": positions");
  check_finite(frame.lengths, where + ": lengths");
  check_finite(frame.angles, where + ": angles");
  check_finite(frame.areas, where + ": areas");
  ++frames_read_;
  return true;
}

void Reader::read_end_record() {
  const std::string& file = input_->name();
  Hasher hasher;
  HashingReader reader(*input_, hasher);
  const Tag tag = reader.tag("the end record");
  if (tag == tag_frame)
    throw_bad_input(file, "more frame records than the " + std::to_string(header_.frames.size()) +
                              " frames the header lists");
  if (tag != tag_end) throw_bad_input(file, "end record: bad tag '" + tag_text(tag) + "'");
  const auto count = reader.value<std::uint64_t>("the end record");
  const std::uint64_t computed = hasher.digest();
  std::uint64_t stored = 0;
  input_->read_exact(&stored, sizeof stored, "the end record");
  if (stored != computed) throw_bad_input(file, "end record: checksum mismatch");
  if (count != header_.frames.size())
    throw_bad_input(file, "end record: " + std::to_string(count) + " frames but the header lists " +
                              std::to_string(header_.frames.size()));
  if (!input_->at_end()) throw_bad_input(file, "trailing bytes after the end record");
}

Writer::Writer(OutputStream& output, Header header) : output_(output), header_(std::move(header)) {
  header_.stages.push_back(invocation_stage());
  validate_header(header_, output_.name());
  Hasher hasher;
  const std::string text = header_text(header_);
  if (text.size() > max_header_text)
    throw_bad_input(output_.name(),
                    "header text is larger than " + std::to_string(max_header_text) + " bytes");
  const auto put = [&](const void* data, std::size_t size) {
    hasher.update(data, size);
    output_.write(data, size);
  };
  put(text.data(), text.size());
  const std::uint64_t face_count = header_.face_count();
  put(tag_connectivity.data(), 4);
  put(&face_count, sizeof face_count);
  put(header_.faces.data(), header_.faces.size() * sizeof(std::uint32_t));
  const std::uint64_t fixed_count = header_.fixed.size();
  put(tag_fixed.data(), 4);
  put(&fixed_count, sizeof fixed_count);
  put(header_.fixed.data(), header_.fixed.size() * sizeof(std::uint32_t));
  const std::uint64_t checksum = hasher.digest();
  output_.write(&checksum, sizeof checksum);
}

void Writer::write(const Frame& frame) {
  const std::string where = output_.name() + ": frame " + std::to_string(frames_written_);
  if (frames_written_ >= header_.frames.size())
    throw Error(ExitCode::other, where, "more frames than the header lists");
  // Step 1: the blocks, known ones (when present) first, each checked for its size.
  struct OutputBlock {
    Tag tag;
    const std::vector<double>* values;
    bool known;
  };
  std::vector<OutputBlock> blocks;
  const auto add_known = [&](const Tag& tag, const std::vector<double>& values) {
    if (values.empty()) return;
    const std::uint64_t expected = expected_block_size(header_, tag);
    if (values.size() != expected)
      throw Error(ExitCode::other, where,
                  "block " + tag_text(tag) + " has " + std::to_string(values.size()) +
                      " values, expected " + std::to_string(expected));
    blocks.push_back({tag, &values, true});
  };
  add_known(tag_positions, frame.positions);
  add_known(tag_lengths, frame.lengths);
  add_known(tag_angles, frame.angles);
  add_known(tag_areas, frame.areas);
  for (const Block& block : frame.other) {
    const bool repeated = std::any_of(blocks.begin(), blocks.end(), [&](const auto& written) {
      return written.tag == block.tag;
    });
    if (repeated || expected_block_size(header_, block.tag) != 0 ||
        block.values.size() > max_unknown_block_values)
      throw Error(ExitCode::other, where, "block " + tag_text(block.tag) + " cannot be written");
    blocks.push_back({block.tag, &block.values, false});
  }
  if (blocks.size() > max_blocks)
    throw Error(
        ExitCode::other, where,
        std::to_string(blocks.size()) + " blocks (at most " + std::to_string(max_blocks) + ")");
  const bool complete =
      header_.kind == Kind::positions
          ? !frame.positions.empty()
          : !frame.lengths.empty() && !frame.angles.empty() && !frame.areas.empty();
  if (!complete)
    throw Error(ExitCode::other, where,
                "frame lacks the blocks of a '" + to_string(header_.kind) + "' stack");

  // The record's fields in order: `put` takes the fixed ones, `put_values` a block's values.
  const std::uint64_t index = frames_written_;
  const auto block_count = static_cast<std::uint32_t>(blocks.size());
  const auto each_field = [&](const auto& put, const auto& put_values) {
    put(tag_frame.data(), 4);
    put(&index, sizeof index);
    put(&block_count, sizeof block_count);
    for (const OutputBlock& block : blocks) {
      const std::uint64_t count = block.values->size();
      put(block.tag.data(), 4);
      put(&count, sizeof count);
      put_values(block);
    }
  };

  // Step 2: the record's checksum. The known blocks are checked for values that are not
  // finite in pieces, each hashed while it is still in the L1 cache (one pass over the frame's
  // memory instead of two); nothing is written before the whole frame has passed.
  Hasher hasher;
  const auto hash = [&](const void* data, std::size_t size) { hasher.update(data, size); };
  each_field(hash, [&](const OutputBlock& block) {
    const std::size_t count = block.values->size();
    constexpr std::size_t piece = 2048;  // 16 KiB
    for (std::size_t begin = 0; begin < count; begin += piece) {
      const double* values = block.values->data() + begin;
      const std::size_t size = std::min<std::size_t>(piece, count - begin);
      const std::size_t bad = block.known ? first_non_finite(values, size) : size;
      if (bad < size)
        throw Error(ExitCode::other, where,
                    "block " + tag_text(block.tag) + ": value " + std::to_string(begin + bad) +
                        " is not finite (refusing to write an invalid stack)");
      hash(values, size * sizeof(double));
    }
  });
  const std::uint64_t checksum = hasher.digest();

  // Step 3: the record.
  const auto write = [&](const void* data, std::size_t size) { output_.write(data, size); };
  each_field(write, [&](const OutputBlock& block) {
    write(block.values->data(), block.values->size() * sizeof(double));
  });
  output_.write(&checksum, sizeof checksum);
  ++frames_written_;
}

void Writer::finish() {
  if (frames_written_ != header_.frames.size())
    throw Error(ExitCode::other, output_.name(),
                "wrote " + std::to_string(frames_written_) + " of " +
                    std::to_string(header_.frames.size()) + " frames");
  Hasher hasher;
  const std::uint64_t count = frames_written_;
  unsigned char record[12];
  std::memcpy(record, tag_end.data(), 4);
  std::memcpy(record + 4, &count, sizeof count);
  hasher.update(record, sizeof record);
  const std::uint64_t checksum = hasher.digest();
  output_.write(record, sizeof record);
  output_.write(&checksum, sizeof checksum);
  output_.flush();
}

std::vector<Frame> read_all_frames(Reader& reader) {
  std::vector<Frame> frames(reader.header().frames.size());
  std::size_t index = 0;
  Frame frame;
  while (reader.next(frame)) frames[index++] = std::move(frame);
  return frames;
}

}  // namespace shellspline::stack
