#pragma once
/// \file
/// The frame-stack format (docs/frame-stack.md): header, streaming reader and writer.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/byte_stream.h"
#include "mesh/topology.h"

namespace shellspline::stack {

/// What a frame holds.
enum class Kind { positions, lta };

std::string to_string(Kind kind);

/// A frame's place on the output time grid.
struct FrameTime {
  std::int64_t time = 0;
  bool key = false;
};

/// Everything before the first frame record.
struct Header {
  Kind kind = Kind::positions;
  std::uint64_t vertex_count = 0;
  std::uint64_t edge_count = 0;
  std::vector<std::uint32_t> faces;    ///< #F*3 vertex indices
  std::vector<std::uint32_t> fixed;    ///< fixed vertex indices, strictly increasing
  std::vector<FrameTime> frames;       ///< one per frame, times strictly increasing
  std::optional<std::int64_t> period;  ///< set for periodic stacks
  std::vector<std::pair<std::string, double>> params;  ///< physical parameters, in order
  std::vector<std::string> stages;                     ///< provenance lines, oldest first
  std::vector<std::string> extra;  ///< unknown header lines, verbatim, passed through

  std::uint64_t face_count() const { return faces.size() / 3; }
  std::uint64_t frame_count() const { return frames.size(); }
  /// The value of parameter `name`, if the stack records it.
  std::optional<double> param(const std::string& name) const;
  /// Sets (or replaces) parameter `name`.
  void set_param(const std::string& name, double value);
  /// Index of the first frame at `time`, if any.
  std::optional<std::size_t> frame_at(std::int64_t time) const;
  /// Number of keyframes.
  std::size_t keyframe_count() const;
};

/// Four-character block tags.
using Tag = std::array<char, 4>;
inline constexpr Tag tag_positions = {'P', 'O', 'S', 'I'};
inline constexpr Tag tag_lengths = {'L', 'E', 'N', 'G'};
inline constexpr Tag tag_angles = {'A', 'N', 'G', 'L'};
inline constexpr Tag tag_areas = {'A', 'R', 'E', 'A'};

/// A block with a tag this library does not interpret, passed through verbatim.
struct Block {
  Tag tag{};
  std::vector<double> values;
};

/// One frame. Empty vectors are absent blocks.
struct Frame {
  std::vector<double> positions;  ///< #V*3, or empty
  std::vector<double> lengths;    ///< #E, or empty
  std::vector<double> angles;     ///< #E, or empty
  std::vector<double> areas;      ///< #F, or empty
  std::vector<Block> other;       ///< unknown blocks

  void clear();
};

/// Reads a stack from a file or stdin ("-"), validating everything as it goes.
class Reader {
 public:
  /// Opens the input and reads and validates the header.
  /// \throw Error (exit 3) naming the file and field for every malformed header.
  explicit Reader(const std::string& path);
  /// As Reader(path), calling `on_header` with the checked header before the topology is
  /// built (tens of milliseconds for a large mesh), e.g. to start work that needs its counts.
  Reader(const std::string& path, const std::function<void(const Header&)>& on_header);
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const Header& header() const { return header_; }
  /// The validated connectivity of the stack's mesh.
  const mesh::Topology& topology() const { return topology_; }
  const std::string& name() const;

  /// Rejects a stack whose kind is not `kind`. \throw Error (exit 3).
  void require_kind(Kind kind) const;

  /// Reads the next frame into `frame` (reusing its storage). Returns false after the last
  /// frame, once the end record and the absence of trailing bytes are verified.
  /// \throw Error (exit 3) naming the frame and block for any corruption or truncation.
  bool next(Frame& frame);

  /// Number of frames read so far.
  std::size_t frames_read() const { return frames_read_; }
  /// The stored checksum of the frame next() read last.
  std::uint64_t last_frame_checksum() const { return last_frame_checksum_; }

 private:
  void read_header(const std::function<void(const Header&)>& on_header);
  void read_end_record();

  std::unique_ptr<InputStream> input_;
  Header header_;
  mesh::Topology topology_;
  std::size_t frames_read_ = 0;
  std::uint64_t last_frame_checksum_ = 0;
  bool finished_ = false;
};

/// Writes a stack to an OutputStream: header first, then frames one at a time, then finish().
class Writer {
 public:
  /// Writes `header` with this run's stage appended to its provenance.
  /// \pre header is consistent (counts, faces, frame times); \throw Error otherwise.
  Writer(OutputStream& output, Header header);

  const Header& header() const { return header_; }

  /// Writes the next frame. \throw Error when there are more frames than the header lists or
  /// a block has the wrong size for the stack's kind.
  void write(const Frame& frame);

  /// Writes the end record. \throw Error when fewer frames were written than the header lists.
  void finish();

 private:
  OutputStream& output_;
  Header header_;
  std::size_t frames_written_ = 0;
};

/// Checks a header's internal consistency (used by the writer, and by the reader after parsing).
/// \throw Error (exit 3) with `where` as the location.
void validate_header(const Header& header, const std::string& where);

/// Reads a whole stack into memory: for tools that need every frame at once.
std::vector<Frame> read_all_frames(Reader& reader);

}  // namespace shellspline::stack
