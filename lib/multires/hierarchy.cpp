#include "multires/hierarchy.h"

#include <xxhash.h>

#include <cinttypes>
#include <cstdio>
#include <sstream>

#include "common/byte_stream.h"
#include "common/error.h"
#include "common/output_file.h"

namespace shellspline::multires {
namespace {

/// base64url digits; a digit carries 5 bits of a value, plus 32 when more digits follow.
constexpr char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

int digit_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '-') return 62;
  if (c == '_') return 63;
  return -1;
}

/// The kept list as gaps minus one (first: the index itself), 5 bits per digit, low bits first.
std::string encode_kept(const std::vector<std::uint32_t>& kept) {
  std::string text;
  std::uint64_t previous = 0;
  for (std::size_t c = 0; c < kept.size(); ++c) {
    std::uint64_t value = c == 0 ? kept[0] : kept[c] - previous - 1;
    previous = kept[c];
    do {
      const std::uint64_t low = value & 31u;
      value >>= 5;
      text += digits[low + (value ? 32u : 0u)];
    } while (value);
  }
  return text;
}

std::string hex(std::uint64_t value) {
  char text[20];
  std::snprintf(text, sizeof text, "%016" PRIx64, value);
  return text;
}

std::uint64_t parse_hex(const std::string& text, const std::string& where) {
  if (text.size() != 16 || text.find_first_not_of("0123456789abcdef") != std::string::npos)
    throw_bad_input(where, "'" + text + "' is not a 16-digit hex checksum");
  return std::stoull(text, nullptr, 16);
}

std::uint64_t parse_count(const std::string& text, const std::string& where) {
  if (text.empty() || text.size() > 10 || text.find_first_not_of("0123456789") != std::string::npos)
    throw_bad_input(where, "'" + text + "' is not a vertex count");
  const std::uint64_t value = std::stoull(text);
  if (value >= 0xffffffffull) throw_bad_input(where, "vertex count " + text + " is too large");
  return value;
}

std::vector<std::string> words_of(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream stream(line);
  std::string word;
  while (stream >> word) words.push_back(word);
  return words;
}

}  // namespace

std::uint64_t connectivity_checksum(const std::vector<std::uint32_t>& faces) {
  return XXH3_64bits(faces.data(), faces.size() * sizeof(std::uint32_t));
}

std::string hierarchy_line(const Hierarchy& hierarchy) {
  return "hierarchy fine-vertices " + std::to_string(hierarchy.fine_vertex_count) +
         " fine-connectivity " + hex(hierarchy.fine_connectivity) + " coarse-vertices " +
         std::to_string(hierarchy.kept.size()) + " coarse-connectivity " +
         hex(hierarchy.coarse_connectivity) + " kept " + encode_kept(hierarchy.kept);
}

bool is_hierarchy_line(const std::string& line) {
  return line.compare(0, 10, "hierarchy ") == 0 || line == "hierarchy";
}

Hierarchy parse_hierarchy_line(const std::string& line, const std::string& where) {
  // Step 1: the fixed sequence of keys and values.
  const std::vector<std::string> words = words_of(line);
  const char* keys[] = {"hierarchy",       "fine-vertices",       "fine-connectivity",
                        "coarse-vertices", "coarse-connectivity", "kept"};
  if (words.size() != 11)
    throw_bad_input(where,
                    "hierarchy line: expected 'hierarchy fine-vertices N fine-connectivity H "
                    "coarse-vertices n coarse-connectivity h kept K'");
  for (std::size_t k = 0; k < 6; ++k)
    if (words[k == 0 ? 0 : 2 * k - 1] != keys[k])
      throw_bad_input(where, std::string("hierarchy line: expected '") + keys[k] + "' as word " +
                                 std::to_string(k == 0 ? 1 : 2 * k));
  Hierarchy hierarchy;
  hierarchy.fine_vertex_count = parse_count(words[2], where + ": fine-vertices");
  hierarchy.fine_connectivity = parse_hex(words[4], where + ": fine-connectivity");
  const std::uint64_t coarse_count = parse_count(words[6], where + ": coarse-vertices");
  hierarchy.coarse_connectivity = parse_hex(words[8], where + ": coarse-connectivity");

  // Step 2: decode the kept list digit by digit, checking every value before storing it.
  const std::string& text = words[10];
  if (coarse_count > hierarchy.fine_vertex_count || coarse_count > text.size())
    throw_bad_input(where, "hierarchy line: " + std::to_string(coarse_count) +
                               " coarse vertices do not fit the kept list");
  hierarchy.kept.reserve(coarse_count);
  std::uint64_t value = 0;
  unsigned shift = 0;
  for (const char c : text) {
    const int digit = digit_value(c);
    if (digit < 0) throw_bad_input(where, "hierarchy line: the kept list has a bad digit");
    if (shift > 30) throw_bad_input(where, "hierarchy line: a kept index is too large");
    value |= static_cast<std::uint64_t>(digit & 31) << shift;
    shift += 5;
    if (digit & 32) continue;
    const std::uint64_t index =
        hierarchy.kept.empty() ? value : std::uint64_t{hierarchy.kept.back()} + value + 1;
    if (index >= hierarchy.fine_vertex_count || hierarchy.kept.size() == coarse_count)
      throw_bad_input(where, "hierarchy line: the kept list does not fit " +
                                 std::to_string(hierarchy.fine_vertex_count) + " fine and " +
                                 std::to_string(coarse_count) + " coarse vertices");
    hierarchy.kept.push_back(static_cast<std::uint32_t>(index));
    value = 0;
    shift = 0;
  }
  if (shift != 0 || hierarchy.kept.size() != coarse_count)
    throw_bad_input(where, "hierarchy line: the kept list has " +
                               std::to_string(hierarchy.kept.size()) + " entries, expected " +
                               std::to_string(coarse_count));
  return hierarchy;
}

std::optional<std::size_t> last_hierarchy_line(const std::vector<std::string>& metadata) {
  for (std::size_t i = metadata.size(); i-- > 0;)
    if (is_hierarchy_line(metadata[i])) return i;
  return std::nullopt;
}

void write_hierarchy_file(const std::string& path, const Hierarchy& hierarchy) {
  OutputFile out(path, false);
  out.stream().write(
      "# shellspline hierarchy: coarse vertex c is fine vertex kept[c] "
      "(docs/multires.md)\n" +
      hierarchy_line(hierarchy) + "\n");
  out.commit();
}

Hierarchy read_hierarchy_file(const std::string& path) {
  InputStream input(path);
  std::string line;
  std::optional<Hierarchy> hierarchy;
  while (input.read_line(line, std::size_t{64} << 20, "hierarchy file")) {
    if (line.empty() || line[0] == '#') continue;
    if (hierarchy) throw_bad_input(input.name(), "more than one hierarchy line");
    hierarchy = parse_hierarchy_line(line, input.name());
  }
  if (!hierarchy) throw_bad_input(input.name(), "no hierarchy line");
  return *hierarchy;
}

void check_hierarchy(const Hierarchy& hierarchy, std::size_t fine_vertex_count,
                     const std::vector<std::uint32_t>& fine_faces, std::size_t coarse_vertex_count,
                     const std::vector<std::uint32_t>& coarse_faces, const std::string& where) {
  if (hierarchy.fine_vertex_count != fine_vertex_count ||
      hierarchy.fine_connectivity != connectivity_checksum(fine_faces))
    throw_bad_input(where, "the hierarchy belongs to another fine mesh (" +
                               std::to_string(hierarchy.fine_vertex_count) +
                               " vertices, connectivity " + hex(hierarchy.fine_connectivity) +
                               ") than the fine stack's (" + std::to_string(fine_vertex_count) +
                               " vertices, connectivity " + hex(connectivity_checksum(fine_faces)) +
                               ")");
  if (hierarchy.kept.size() != coarse_vertex_count ||
      hierarchy.coarse_connectivity != connectivity_checksum(coarse_faces))
    throw_bad_input(where, "the hierarchy belongs to another coarse mesh (" +
                               std::to_string(hierarchy.kept.size()) + " vertices, connectivity " +
                               hex(hierarchy.coarse_connectivity) + ") than the coarse stack's (" +
                               std::to_string(coarse_vertex_count) + " vertices, connectivity " +
                               hex(connectivity_checksum(coarse_faces)) + ")");
}

}  // namespace shellspline::multires
