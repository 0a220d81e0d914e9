#include "mesh/mesh_formats.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/error.h"

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the PLY code assumes a little-endian host");

namespace shellspline::mesh {
namespace {

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

/// The whitespace-separated words of one line.
std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t begin = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > begin) words.push_back(line.substr(begin, i - begin));
  }
  return words;
}

/// Walks the lines of a text file, counting them for messages.
class Lines {
 public:
  Lines(const std::string& path, const std::string& content) : path_(path), content_(content) {}

  /// The next line (without '\n'), or false at the end.
  bool next(std::string_view& line) {
    if (position_ >= content_.size()) return false;
    const std::size_t end = std::min(content_.find('\n', position_), content_.size());
    line = std::string_view(content_).substr(position_, end - position_);
    position_ = end + 1;
    ++number_;
    return true;
  }
  std::size_t position() const { return position_; }
  std::string where() const { return path_ + ": line " + std::to_string(number_); }

 private:
  const std::string& path_;
  const std::string& content_;
  std::size_t position_ = 0;
  std::size_t number_ = 0;
};

double parse_double(std::string_view word, const std::string& where) {
  double value = 0;
  const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
  if (error != std::errc() || end != word.data() + word.size())
    throw_bad_input(where, "'" + std::string(word.substr(0, 40)) + "' is not a number");
  return value;
}

long long parse_integer(std::string_view word, const std::string& where) {
  long long value = 0;
  const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
  if (error != std::errc() || end != word.data() + word.size())
    throw_bad_input(where, "'" + std::string(word.substr(0, 40)) + "' is not an integer");
  return value;
}

void check_faces(const std::string& path, const MeshData& mesh) {
  if (mesh.faces.empty()) throw_bad_input(path, "the mesh has no faces");
  const std::size_t vertex_count = mesh.positions.size() / 3;
  for (std::size_t i = 0; i < mesh.faces.size(); ++i)
    if (mesh.faces[i] >= vertex_count)
      throw_bad_input(path, "face " + std::to_string(i / 3) + " has vertex index " +
                                std::to_string(mesh.faces[i]) + " but the mesh has " +
                                std::to_string(vertex_count) + " vertices");
}

void append_number(std::string& out, double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  out.append(text, result.ptr);
}

void append_index(std::string& out, std::uint64_t value) {
  char text[24];
  const auto result = std::to_chars(text, text + sizeof text, value);
  out.append(text, result.ptr);
}

// ---- PLY ----

enum class PlyType { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

bool parse_ply_type(std::string_view name, PlyType& type) {
  static const std::pair<const char*, PlyType> names[] = {
      {"char", PlyType::int8},      {"int8", PlyType::int8},       {"uchar", PlyType::uint8},
      {"uint8", PlyType::uint8},    {"short", PlyType::int16},     {"int16", PlyType::int16},
      {"ushort", PlyType::uint16},  {"uint16", PlyType::uint16},   {"int", PlyType::int32},
      {"int32", PlyType::int32},    {"uint", PlyType::uint32},     {"uint32", PlyType::uint32},
      {"float", PlyType::float32},  {"float32", PlyType::float32}, {"double", PlyType::float64},
      {"float64", PlyType::float64}};
  for (const auto& [text, value] : names)
    if (name == text) {
      type = value;
      return true;
    }
  return false;
}

std::size_t ply_size(PlyType type) {
  switch (type) {
    case PlyType::int8:
    case PlyType::uint8:
      return 1;
    case PlyType::int16:
    case PlyType::uint16:
      return 2;
    case PlyType::int32:
    case PlyType::uint32:
    case PlyType::float32:
      return 4;
    case PlyType::float64:
      return 8;
  }
  return 8;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::float32;
  bool is_list = false;
  PlyType count_type = PlyType::uint8;
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyEncoding { ascii, binary_little_endian, binary_big_endian };

/// Where a PLY value is, for messages (built only when one is needed).
struct PlyPlace {
  const std::string& element;
  std::uint64_t index;
  std::string text() const { return "PLY element " + element + " " + std::to_string(index); }
};

/// Reads PLY values one at a time from the body, in any encoding.
class PlyBody {
 public:
  PlyBody(const std::string& path, const std::string& content, std::size_t begin,
          PlyEncoding encoding)
      : path_(path), content_(content), position_(begin), encoding_(encoding) {}

  double value(PlyType type, const PlyPlace& place) {
    if (encoding_ == PlyEncoding::ascii) {
      const std::string_view text = word(place);
      double parsed = 0;
      const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), parsed);
      if (error != std::errc() || end != text.data() + text.size())
        throw_bad_input(
            path_, place.text() + ": '" + std::string(text.substr(0, 40)) + "' is not a number");
      return parsed;
    }
    const std::size_t size = ply_size(type);
    if (content_.size() - position_ < size)
      throw_bad_input(path_, "truncated: the data ends inside " + place.text());
    unsigned char bytes[8];
    std::memcpy(bytes, content_.data() + position_, size);
    position_ += size;
    if (encoding_ == PlyEncoding::binary_big_endian) std::reverse(bytes, bytes + size);
    switch (type) {
      case PlyType::int8:
        return static_cast<double>(static_cast<std::int8_t>(bytes[0]));
      case PlyType::uint8:
        return static_cast<double>(bytes[0]);
      case PlyType::int16:
        return load<std::int16_t>(bytes);
      case PlyType::uint16:
        return load<std::uint16_t>(bytes);
      case PlyType::int32:
        return load<std::int32_t>(bytes);
      case PlyType::uint32:
        return load<std::uint32_t>(bytes);
      case PlyType::float32:
        return load<float>(bytes);
      case PlyType::float64:
        return load<double>(bytes);
    }
    return 0;
  }

  /// A list length or vertex index: a non-negative integer.
  std::uint64_t index(PlyType type, const PlyPlace& place) {
    const double v = value(type, place);
    if (!(v >= 0) || v != std::floor(v) || v > 4294967295.0)
      throw_bad_input(path_, place.text() + ": " + std::to_string(v) + " is not a valid index");
    return static_cast<std::uint64_t>(v);
  }

  /// Bytes left, for checking element counts before allocating.
  std::size_t remaining() const { return content_.size() - position_; }
  bool ascii() const { return encoding_ == PlyEncoding::ascii; }
  bool at_end() {
    while (position_ < content_.size() &&
           (is_space(content_[position_]) || content_[position_] == '\n'))
      ++position_;
    return position_ >= content_.size();
  }

 private:
  template <typename T>
  static double load(const unsigned char* bytes) {
    T value;
    std::memcpy(&value, bytes, sizeof value);
    return static_cast<double>(value);
  }

  std::string_view word(const PlyPlace& place) {
    while (position_ < content_.size() &&
           (is_space(content_[position_]) || content_[position_] == '\n'))
      ++position_;
    const std::size_t begin = position_;
    while (position_ < content_.size() && !is_space(content_[position_]) &&
           content_[position_] != '\n')
      ++position_;
    if (position_ == begin)
      throw_bad_input(path_, "truncated: the data ends inside " + place.text());
    return std::string_view(content_).substr(begin, position_ - begin);
  }

  const std::string& path_;
  const std::string& content_;
  std::size_t position_;
  PlyEncoding encoding_;
};

}  // namespace

MeshData read_obj(const std::string& path, const std::string& content) {
  MeshData mesh;
  Lines lines(path, content);
  std::string_view line;
  while (lines.next(line)) {
    const std::vector<std::string_view> words = split(line);
    if (words.empty()) continue;
    if (words[0] == "v") {
      if (words.size() < 4) throw_bad_input(lines.where(), "a vertex needs three coordinates");
      for (int c = 1; c <= 3; ++c) mesh.positions.push_back(parse_double(words[c], lines.where()));
    } else if (words[0] == "f") {
      if (words.size() != 4)
        throw_bad_input(lines.where(), "face with " + std::to_string(words.size() - 1) +
                                           " vertices: only triangles are supported");
      const auto defined = static_cast<long long>(mesh.positions.size() / 3);
      for (int c = 1; c <= 3; ++c) {
        // "i", "i/t", "i//n" or "i/t/n"; negative indices count back from the last vertex.
        const std::string_view word = words[c].substr(0, words[c].find('/'));
        long long index = parse_integer(word, lines.where());
        index = index < 0 ? defined + index : index - 1;
        if (index < 0 || index >= defined)
          throw_bad_input(lines.where(), "face refers to vertex " + std::string(word) +
                                             ", which is not defined before it");
        mesh.faces.push_back(static_cast<std::uint32_t>(index));
      }
    }
  }
  check_faces(path, mesh);
  return mesh;
}

MeshData read_off(const std::string& path, const std::string& content) {
  MeshData mesh;
  Lines lines(path, content);
  std::string_view line;
  std::vector<std::string_view> words;
  // Next line with content, comments stripped.
  const auto next_words = [&]() {
    while (lines.next(line)) {
      words = split(line.substr(0, line.find('#')));
      if (!words.empty()) return true;
    }
    return false;
  };

  // Step 1: "OFF" (or COFF, NOFF, ...), then the counts, possibly on the same line.
  if (!next_words() || words[0].size() < 3 || words[0].substr(words[0].size() - 3) != "OFF")
    throw_bad_input(path, "not an OFF file (no 'OFF' line)");
  if (words[0].find_first_of("n4") != std::string_view::npos ||
      (words.size() > 1 && words[1] == "BINARY"))
    throw_bad_input(path, "only ASCII OFF in three dimensions is supported");
  words.erase(words.begin());
  if (words.empty() && !next_words()) throw_bad_input(path, "truncated: no vertex and face counts");
  if (words.size() < 2) throw_bad_input(lines.where(), "expected the vertex, face and edge counts");
  const long long vertex_count = parse_integer(words[0], lines.where());
  const long long face_count = parse_integer(words[1], lines.where());
  // Every vertex and face takes at least 6 bytes of text: check before allocating.
  const auto room = static_cast<long long>((content.size() - lines.position()) / 6 + 1);
  if (vertex_count < 0 || face_count < 0 || vertex_count > room || face_count > room)
    throw_bad_input(lines.where(), "counts do not fit the file");

  // Step 2: vertices (extra values such as colours are ignored), then triangles.
  mesh.positions.reserve(3 * static_cast<std::size_t>(vertex_count));
  for (long long v = 0; v < vertex_count; ++v) {
    if (!next_words()) throw_bad_input(path, "truncated: the file ends inside the vertices");
    if (words.size() < 3) throw_bad_input(lines.where(), "a vertex needs three coordinates");
    for (int c = 0; c < 3; ++c) mesh.positions.push_back(parse_double(words[c], lines.where()));
  }
  mesh.faces.reserve(3 * static_cast<std::size_t>(face_count));
  for (long long f = 0; f < face_count; ++f) {
    if (!next_words()) throw_bad_input(path, "truncated: the file ends inside the faces");
    const long long corners = parse_integer(words[0], lines.where());
    if (corners != 3)
      throw_bad_input(lines.where(), "face with " + std::to_string(corners) +
                                         " vertices: only triangles are supported");
    if (words.size() < 4) throw_bad_input(lines.where(), "a triangle needs three vertex indices");
    for (int c = 1; c <= 3; ++c) {
      const long long index = parse_integer(words[c], lines.where());
      if (index < 0 || index >= vertex_count)
        throw_bad_input(lines.where(),
                        "vertex index " + std::to_string(index) + " is out of range");
      mesh.faces.push_back(static_cast<std::uint32_t>(index));
    }
  }
  check_faces(path, mesh);
  return mesh;
}

MeshData read_ply(const std::string& path, const std::string& content) {
  // Step 1: the header.
  Lines lines(path, content);
  std::string_view line;
  if (!lines.next(line) || split(line).size() != 1 || split(line)[0] != "ply")
    throw_bad_input(path, "not a PLY file (no 'ply' line)");
  PlyEncoding encoding = PlyEncoding::ascii;
  bool have_format = false, ended = false;
  std::vector<PlyElement> elements;
  while (lines.next(line)) {
    const std::vector<std::string_view> words = split(line);
    if (words.empty() || words[0] == "comment" || words[0] == "obj_info") continue;
    if (words[0] == "end_header") {
      ended = true;
      break;
    }
    if (words[0] == "format") {
      if (words.size() != 3) throw_bad_input(lines.where(), "expected 'format ENCODING 1.0'");
      if (words[1] == "ascii") {
        encoding = PlyEncoding::ascii;
      } else if (words[1] == "binary_little_endian") {
        encoding = PlyEncoding::binary_little_endian;
      } else if (words[1] == "binary_big_endian") {
        encoding = PlyEncoding::binary_big_endian;
      } else {
        throw_bad_input(lines.where(), "unknown PLY format '" + std::string(words[1]) + "'");
      }
      have_format = true;
    } else if (words[0] == "element") {
      if (words.size() != 3) throw_bad_input(lines.where(), "expected 'element NAME COUNT'");
      const long long count = parse_integer(words[2], lines.where());
      if (count < 0) throw_bad_input(lines.where(), "negative element count");
      elements.push_back({std::string(words[1]), static_cast<std::uint64_t>(count), {}});
    } else if (words[0] == "property") {
      if (elements.empty()) throw_bad_input(lines.where(), "property before any element");
      PlyProperty property;
      bool known = false;
      if (words.size() == 5 && words[1] == "list") {
        property.is_list = true;
        known = parse_ply_type(words[2], property.count_type) &&
                parse_ply_type(words[3], property.type);
        property.name = std::string(words[4]);
      } else if (words.size() == 3) {
        known = parse_ply_type(words[1], property.type);
        property.name = std::string(words[2]);
      }
      if (!known) throw_bad_input(lines.where(), "malformed property");
      elements.back().properties.push_back(property);
    } else {
      throw_bad_input(lines.where(),
                      "unknown header line '" + std::string(line.substr(0, 40)) + "'");
    }
  }
  if (!ended) throw_bad_input(path, "truncated: no 'end_header' line");
  if (!have_format) throw_bad_input(path, "PLY header: missing 'format' line");

  // Step 2: the elements, in order; vertices give x, y, z, faces their index list.
  MeshData mesh;
  PlyBody body(path, content, lines.position(), encoding);
  std::uint64_t vertex_count = 0;
  for (const PlyElement& element : elements) {
    const bool is_vertex = element.name == "vertex";
    const bool is_face = element.name == "face";
    std::size_t minimal_size = 0;
    int coordinate_of[3] = {-1, -1, -1};
    int index_list = -1;
    for (std::size_t p = 0; p < element.properties.size(); ++p) {
      const PlyProperty& property = element.properties[p];
      minimal_size +=
          body.ascii() ? 2 : ply_size(property.is_list ? property.count_type : property.type);
      for (int c = 0; c < 3; ++c)
        if (is_vertex && !property.is_list && property.name == std::string(1, char('x' + c)))
          coordinate_of[c] = static_cast<int>(p);
      if (is_face && property.is_list &&
          (property.name == "vertex_indices" || property.name == "vertex_index"))
        index_list = static_cast<int>(p);
    }
    if (minimal_size > 0 && element.count > body.remaining() / minimal_size)
      throw_bad_input(path, "PLY element " + element.name + ": " + std::to_string(element.count) +
                                " entries do not fit the file");
    if (is_vertex) {
      if (coordinate_of[0] < 0 || coordinate_of[1] < 0 || coordinate_of[2] < 0)
        throw_bad_input(path, "PLY element vertex: no x, y and z properties");
      vertex_count = element.count;
      mesh.positions.resize(3 * static_cast<std::size_t>(element.count));
    }
    if (is_face) {
      if (index_list < 0) throw_bad_input(path, "PLY element face: no vertex_indices list");
      mesh.faces.reserve(3 * static_cast<std::size_t>(element.count));
    }
    if (element.properties.empty()) continue;
    for (std::uint64_t e = 0; e < element.count; ++e) {
      const PlyPlace what{element.name, e};
      for (std::size_t p = 0; p < element.properties.size(); ++p) {
        const PlyProperty& property = element.properties[p];
        if (!property.is_list) {
          const double value = body.value(property.type, what);
          for (int c = 0; c < 3; ++c)
            if (static_cast<int>(p) == coordinate_of[c]) mesh.positions[3 * e + c] = value;
          continue;
        }
        const std::uint64_t length = body.index(property.count_type, what);
        if (static_cast<int>(p) == index_list && length != 3)
          throw_bad_input(path, "face " + std::to_string(e) + " has " + std::to_string(length) +
                                    " vertices: only triangles are supported");
        for (std::uint64_t i = 0; i < length; ++i) {
          const std::uint64_t index = body.index(property.type, what);
          if (static_cast<int>(p) == index_list) {
            if (index >= vertex_count)
              throw_bad_input(path, "face " + std::to_string(e) + " has vertex index " +
                                        std::to_string(index) + " but the mesh has " +
                                        std::to_string(vertex_count) + " vertices");
            mesh.faces.push_back(static_cast<std::uint32_t>(index));
          }
        }
      }
    }
  }
  if (!body.at_end()) throw_bad_input(path, "bytes after the last PLY element");
  check_faces(path, mesh);
  return mesh;
}

std::string obj_text(const std::vector<double>& positions,
                     const std::vector<std::uint32_t>& faces) {
  std::string out = "# written by shellspline (coordinates round-trip exactly)\n";
  out.reserve(out.size() + 30 * positions.size() + 12 * faces.size());
  for (std::size_t v = 0; v < positions.size(); v += 3) {
    out += "v";
    for (int c = 0; c < 3; ++c) {
      out += ' ';
      append_number(out, positions[v + c]);
    }
    out += '\n';
  }
  for (std::size_t f = 0; f < faces.size(); f += 3) {
    out += "f";
    for (int c = 0; c < 3; ++c) {
      out += ' ';
      append_index(out, std::uint64_t{faces[f + c]} + 1);
    }
    out += '\n';
  }
  return out;
}

std::string off_text(const std::vector<double>& positions,
                     const std::vector<std::uint32_t>& faces) {
  std::string out = "OFF\n# written by shellspline (coordinates round-trip exactly)\n";
  append_index(out, positions.size() / 3);
  out += ' ';
  append_index(out, faces.size() / 3);
  out += " 0\n";
  for (std::size_t v = 0; v < positions.size(); v += 3) {
    for (int c = 0; c < 3; ++c) {
      if (c) out += ' ';
      append_number(out, positions[v + c]);
    }
    out += '\n';
  }
  for (std::size_t f = 0; f < faces.size(); f += 3) {
    out += "3";
    for (int c = 0; c < 3; ++c) {
      out += ' ';
      append_index(out, faces[f + c]);
    }
    out += '\n';
  }
  return out;
}

std::string ply_bytes(const std::vector<double>& positions,
                      const std::vector<std::uint32_t>& faces) {
  std::string out =
      "ply\nformat binary_little_endian 1.0\ncomment written by shellspline\nelement vertex " +
      std::to_string(positions.size() / 3) +
      "\nproperty double x\nproperty double y\nproperty double z\nelement face " +
      std::to_string(faces.size() / 3) + "\nproperty list uchar uint vertex_indices\nend_header\n";
  const std::size_t header_size = out.size();
  out.resize(header_size + positions.size() * sizeof(double) + faces.size() / 3 * 13);
  char* cursor = out.data() + header_size;
  if (!positions.empty()) std::memcpy(cursor, positions.data(), positions.size() * sizeof(double));
  cursor += positions.size() * sizeof(double);
  for (std::size_t f = 0; f < faces.size(); f += 3) {
    *cursor++ = 3;
    std::memcpy(cursor, &faces[f], 3 * sizeof(std::uint32_t));
    cursor += 3 * sizeof(std::uint32_t);
  }
  return out;
}

}  // namespace shellspline::mesh
