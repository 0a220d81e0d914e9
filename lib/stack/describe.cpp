#include "stack/describe.h"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>

#include "shellspline/version.h"

namespace shellspline::stack {
namespace {

std::string json_string(const std::string& text) {
  std::string quoted = "\"";
  for (const char c : text) {
    switch (c) {
      case '"':
        quoted += "\\\"";
        break;
      case '\\':
        quoted += "\\\\";
        break;
      case '\n':
        quoted += "\\n";
        break;
      case '\t':
        quoted += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char escaped[8];
          std::snprintf(escaped, sizeof escaped, "\\u%04x", c);
          quoted += escaped;
        } else {
          quoted += c;
        }
    }
  }
  return quoted + "\"";
}

std::string round_trip_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

std::string hex(std::uint64_t value) {
  char text[20];
  std::snprintf(text, sizeof text, "%016" PRIx64, value);
  return text;
}

struct FrameSummary {
  std::string blocks;
  std::string checksum;
  double extent = 0;  ///< bounding-box diagonal of the positions, when present
};

FrameSummary summarize(const Frame& frame, std::uint64_t checksum) {
  FrameSummary summary;
  const auto add = [&](const std::vector<double>& values, const char* tag) {
    if (values.empty()) return;
    if (!summary.blocks.empty()) summary.blocks += ",";
    summary.blocks += tag;
  };
  add(frame.positions, "POSI");
  add(frame.lengths, "LENG");
  add(frame.angles, "ANGL");
  add(frame.areas, "AREA");
  for (const Block& block : frame.other) {
    if (!summary.blocks.empty()) summary.blocks += ",";
    summary.blocks += std::string(block.tag.begin(), block.tag.end());
  }
  summary.checksum = hex(checksum);
  if (!frame.positions.empty()) {
    double low[3], high[3];
    for (int c = 0; c < 3; ++c) {
      low[c] = std::numeric_limits<double>::infinity();
      high[c] = -low[c];
    }
    for (std::size_t i = 0; i < frame.positions.size(); ++i) {
      low[i % 3] = std::min(low[i % 3], frame.positions[i]);
      high[i % 3] = std::max(high[i % 3], frame.positions[i]);
    }
    summary.extent = std::hypot(high[0] - low[0], high[1] - low[1], high[2] - low[2]);
  }
  return summary;
}

}  // namespace

std::string describe(Reader& reader, bool json) {
  const Header& header = reader.header();
  const mesh::Topology& topology = reader.topology();
  std::vector<FrameSummary> frames;
  Frame frame;
  while (reader.next(frame)) frames.push_back(summarize(frame, reader.last_frame_checksum()));
  const std::size_t boundary = topology.edge_count() - topology.interior_edge_count();

  std::string out;
  if (json) {
    out += "{\n  \"file\": " + json_string(reader.name()) + ",\n";
    out += "  \"format\": \"shellstack " + std::to_string(frame_stack_version_major) + "\",\n";
    out += "  \"kind\": " + json_string(to_string(header.kind)) + ",\n";
    out += "  \"vertices\": " + std::to_string(header.vertex_count) + ",\n";
    out += "  \"faces\": " + std::to_string(header.face_count()) + ",\n";
    out += "  \"edges\": " + std::to_string(header.edge_count) + ",\n";
    out += "  \"boundary_edges\": " + std::to_string(boundary) + ",\n";
    out += "  \"fixed\": " + std::to_string(header.fixed.size()) + ",\n";
    out += "  \"period\": " + (header.period ? std::to_string(*header.period) : "null") + ",\n";
    out += "  \"params\": {";
    for (std::size_t i = 0; i < header.params.size(); ++i)
      out += (i ? ", " : "") + json_string(header.params[i].first) + ": " +
             round_trip_text(header.params[i].second);
    out += "},\n  \"frames\": [\n";
    for (std::size_t i = 0; i < frames.size(); ++i) {
      out += "    {\"index\": " + std::to_string(i) +
             ", \"time\": " + std::to_string(header.frames[i].time) +
             ", \"key\": " + (header.frames[i].key ? "true" : "false") +
             ", \"blocks\": " + json_string(frames[i].blocks) +
             ", \"checksum\": " + json_string(frames[i].checksum);
      if (frames[i].extent > 0) out += ", \"extent\": " + round_trip_text(frames[i].extent);
      out += std::string("}") + (i + 1 < frames.size() ? "," : "") + "\n";
    }
    out += "  ],\n  \"stages\": [";
    for (std::size_t i = 0; i < header.stages.size(); ++i)
      out += (i ? ", " : "") + json_string(header.stages[i]);
    out += "],\n  \"metadata\": [";
    for (std::size_t i = 0; i < header.extra.size(); ++i)
      out += (i ? ", " : "") + json_string(header.extra[i]);
    out += "]\n}\n";
    return out;
  }
  out += reader.name() + ": frame stack, format " + std::to_string(frame_stack_version_major) +
         ".x, kind " + to_string(header.kind) + "\n";
  out += "  mesh: " + std::to_string(header.vertex_count) + " vertices, " +
         std::to_string(header.face_count()) + " faces, " + std::to_string(header.edge_count) +
         " edges (" + std::to_string(boundary) + " on the boundary)\n";
  out += "  fixed vertices: " + std::to_string(header.fixed.size()) + "\n";
  if (header.period) out += "  period: " + std::to_string(*header.period) + "\n";
  if (!header.params.empty()) {
    out += "  params:";
    for (const auto& [name, value] : header.params)
      out += " " + name + "=" + round_trip_text(value);
    out += "\n";
  }
  out += "  frames: " + std::to_string(frames.size()) + " (" +
         std::to_string(header.keyframe_count()) + " keyframes), all checksums verified\n";
  for (std::size_t i = 0; i < frames.size(); ++i) {
    char line[160];
    std::snprintf(line, sizeof line, "    %4zu  t=%-6lld %-3s  %-19s  %s", i,
                  static_cast<long long>(header.frames[i].time), header.frames[i].key ? "key" : "",
                  frames[i].blocks.c_str(), frames[i].checksum.c_str());
    out += line;
    if (frames[i].extent > 0) out += "  extent " + round_trip_text(frames[i].extent).substr(0, 10);
    out += "\n";
  }
  out += "  provenance:\n";
  for (std::size_t i = 0; i < header.stages.size(); ++i)
    out += "    " + std::to_string(i + 1) + ". " + header.stages[i] + "\n";
  if (!header.extra.empty()) {
    out += "  other metadata:\n";
    for (const std::string& line : header.extra) out += "    " + line + "\n";
  }
  return out;
}

}  // namespace shellspline::stack
