#include "lta/reference.h"

#include <xxhash.h>

#include <cinttypes>
#include <cstdio>
#include <sstream>

#include "cl/runtime.h"
#include "common/error.h"
#include "mesh/validate.h"

namespace shellspline::lta {

void reference_weights(const mesh::Topology& topology, const std::vector<double>& lengths,
                       const std::vector<double>& areas, const std::string& where,
                       ReferenceWeights& out) {
  const std::size_t edge_count = topology.edge_count();
  const std::size_t face_count = topology.face_count();
  for (std::size_t e = 0; e < edge_count; ++e)
    if (!(lengths[e] > 0.0))
      throw_bad_input(where, "reference edge " + std::to_string(e) + " has no positive length");
  for (std::size_t t = 0; t < face_count; ++t)
    if (!(areas[t] > 0.0))
      throw_bad_input(where, "reference face " + std::to_string(t) + " has no positive area");
  out.lengths.resize(edge_count);
  out.angles.resize(edge_count);
  out.areas.resize(face_count);
  for (std::size_t e = 0; e < edge_count; ++e) {
    const std::uint32_t f2 = topology.edge_faces[2 * e + 1];
    const double area_measure =
        (areas[topology.edge_faces[2 * e]] + (f2 == mesh::no_index ? 0.0 : areas[f2])) / 3.0;
    const double length_squared = lengths[e] * lengths[e];
    out.lengths[e] = area_measure / length_squared;
    out.angles[e] = f2 == mesh::no_index ? 0.0 : length_squared / area_measure;
  }
  for (std::size_t t = 0; t < face_count; ++t) out.areas[t] = 1.0 / areas[t];
}

std::optional<ReferenceRecord> read_reference_record(const stack::Header& header) {
  const std::string key = reference_record_key;
  for (const std::string& line : header.extra) {
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word != key) continue;
    ReferenceRecord record;
    std::string kind;
    words >> kind;
    if (kind == "first") return record;
    if (kind == "stack") {
      record.constant = false;
      words >> record.fingerprint;
      std::getline(words >> std::ws, record.name);
      if (record.fingerprint.size() == 16 &&
          record.fingerprint.find_first_not_of("0123456789abcdef") == std::string::npos)
        return record;
    }
    throw_bad_input("header", "malformed '" + key + "' line: '" + line + "'");
  }
  return std::nullopt;
}

void write_reference_record(stack::Header& header, const ReferenceRecord& record) {
  const std::string key = reference_record_key;
  std::string line = key + (record.constant ? " first" : " stack " + record.fingerprint);
  if (!record.constant && !record.name.empty()) {
    std::string name = record.name;
    for (char& c : name)
      if (c == '\n' || c == '\r') c = ' ';
    line += " " + name;
  }
  for (std::string& existing : header.extra)
    if (existing.compare(0, key.size(), key) == 0 &&
        (existing.size() == key.size() || existing[key.size()] == ' ')) {
      existing = line;
      return;
    }
  header.extra.push_back(line);
}

struct ReferenceStack::State {
  stack::Reader reader;
  const mesh::Topology& topology;
  std::vector<std::int64_t> times;
  shells::DescriptorEvaluator evaluator;
  shells::Descriptors descriptors;
  stack::Frame frame;
  std::vector<std::uint64_t> checksums;

  State(const std::string& path, const mesh::Topology& spline_topology)
      : reader(path),
        topology(spline_topology),
        evaluator(spline_topology, opencl::Runtime::instance()) {}
};

ReferenceStack::ReferenceStack(const std::string& path, const mesh::Topology& topology,
                               const std::vector<std::int64_t>& times)
    : state_(std::make_unique<State>(path, topology)) {
  stack::Reader& reader = state_->reader;
  reader.require_kind(stack::Kind::positions);
  const stack::Header& header = reader.header();
  if (header.vertex_count != topology.vertex_count || header.faces != topology.faces)
    throw_bad_input(reader.name(), "the reference shells' mesh differs from the spline's (" +
                                       std::to_string(header.vertex_count) + " vertices, " +
                                       std::to_string(header.face_count()) + " faces; expected " +
                                       std::to_string(topology.vertex_count) + " and " +
                                       std::to_string(topology.face_count()) + ")");
  bool same_times = header.frames.size() == times.size();
  for (std::size_t k = 0; same_times && k < times.size(); ++k)
    same_times = header.frames[k].time == times[k];
  if (!same_times)
    throw_bad_input(reader.name(), "reference shells at " + std::to_string(header.frames.size()) +
                                       " frame times do not match the spline's " +
                                       std::to_string(times.size()) + " frames at times " +
                                       std::to_string(times.front()) + ".." +
                                       std::to_string(times.back()) +
                                       " (one reference shell per output frame is needed)");
  state_->times = times;
}

ReferenceStack::~ReferenceStack() = default;

const std::string& ReferenceStack::name() const {
  return state_->reader.name();
}

void ReferenceStack::next(ReferenceWeights& weights, std::vector<double>* positions) {
  State& state = *state_;
  const std::size_t index = state.checksums.size();
  const std::string where = state.reader.name() + ": frame " + std::to_string(index);
  if (index >= state.times.size() || !state.reader.next(state.frame))
    throw_bad_input(where, "no reference shell left");
  state.checksums.push_back(state.reader.last_frame_checksum());
  mesh::check_shell(state.topology, state.frame.positions, where);
  state.evaluator.evaluate(state.frame.positions, state.descriptors);
  reference_weights(state.topology, state.descriptors.lengths, state.descriptors.areas, where,
                    weights);
  if (positions) positions->swap(state.frame.positions);
  if (state.checksums.size() == state.times.size() && state.reader.next(state.frame))
    throw_bad_input(state.reader.name(), "more frames than the header lists");
}

std::string ReferenceStack::fingerprint() const {
  const std::vector<std::uint64_t>& sums = state_->checksums;
  const XXH64_hash_t hash = XXH3_64bits(sums.data(), sums.size() * sizeof(std::uint64_t));
  char text[17];
  std::snprintf(text, sizeof text, "%016" PRIx64, static_cast<std::uint64_t>(hash));
  return text;
}

}  // namespace shellspline::lta
