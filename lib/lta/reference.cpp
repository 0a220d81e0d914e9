#include "lta/reference.h"

#include <xxhash.h>

#include <algorithm>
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

namespace {

/// Reference shells per `lta-reference-frames` line: far below the 1 MiB line limit.
constexpr std::size_t shells_per_line = 4096;

std::string hex64(std::uint64_t value) {
  char text[17];
  std::snprintf(text, sizeof text, "%016" PRIx64, value);
  return text;
}

bool parse_hex64(const std::string& text, std::uint64_t& value) {
  if (text.size() != 16 || text.find_first_not_of("0123456789abcdef") != std::string::npos)
    return false;
  value = std::stoull(text, nullptr, 16);
  return true;
}

bool parse_time(const std::string& text, std::int64_t& value) {
  std::istringstream stream(text);
  return static_cast<bool>(stream >> value) && stream.peek() == std::char_traits<char>::eof();
}

/// True when `line` has the header key `key`.
bool has_key(const std::string& line, const std::string& key) {
  return line.compare(0, key.size(), key) == 0 &&
         (line.size() == key.size() || line[key.size()] == ' ');
}

}  // namespace

std::uint64_t descriptor_hash(const std::vector<double>& lengths,
                              const std::vector<double>& areas) {
  std::vector<double> values(lengths);
  values.insert(values.end(), areas.begin(), areas.end());
  return XXH3_64bits(values.data(), values.size() * sizeof(double));
}

std::uint64_t shell_hash(const std::vector<double>& positions) {
  return XXH3_64bits(positions.data(), positions.size() * sizeof(double));
}

std::optional<ReferenceRecord> read_reference_record(const stack::Header& header) {
  const std::string key = reference_record_key;
  const std::string frames_key = reference_frames_key;
  std::optional<ReferenceRecord> record;
  // Step 1: the `lta-reference` line.
  for (const std::string& line : header.extra) {
    if (!has_key(line, key)) continue;
    std::istringstream words(line.substr(key.size()));
    std::string kind, time, hash, rest;
    words >> kind;
    record.emplace();
    bool valid = false;
    if (kind == "first") {
      words >> time >> hash >> rest;
      std::int64_t t = 0;
      if (time.empty()) {
        valid = true;
      } else if (parse_time(time, t) && parse_hex64(hash, record->descriptors) && rest.empty()) {
        record->time = t;
        valid = true;
      }
    } else if (kind == "stack") {
      record->constant = false;
      words >> record->fingerprint;
      std::getline(words >> std::ws, record->name);
      std::uint64_t fingerprint = 0;
      valid = parse_hex64(record->fingerprint, fingerprint);
    }
    if (!valid) throw_bad_input("header", "malformed '" + key + "' line: '" + line + "'");
    break;
  }
  // Step 2: the `lta-reference-frames` lines of a per-frame reference, times increasing.
  for (const std::string& line : header.extra) {
    if (!has_key(line, frames_key)) continue;
    if (!record || record->constant)
      throw_bad_input("header", "'" + frames_key + "' without a per-frame '" + key + "' line");
    std::istringstream words(line.substr(frames_key.size()));
    std::string entry;
    while (words >> entry) {
      const std::size_t colon = entry.find(':');
      std::int64_t time = 0;
      std::uint64_t hash = 0;
      if (colon == std::string::npos || !parse_time(entry.substr(0, colon), time) ||
          !parse_hex64(entry.substr(colon + 1), hash) ||
          (!record->shells.empty() && time <= record->shells.back().first))
        throw_bad_input("header", "malformed '" + frames_key + "' entry '" + entry + "'");
      record->shells.emplace_back(time, hash);
    }
  }
  return record;
}

void write_reference_record(stack::Header& header, const ReferenceRecord& record) {
  const std::string key = reference_record_key;
  const std::string frames_key = reference_frames_key;
  // Step 1: the `lta-reference` line, in place of an earlier one.
  std::string line = key;
  if (record.constant) {
    line += " first";
    if (record.time) line += " " + std::to_string(*record.time) + " " + hex64(record.descriptors);
  } else {
    line += " stack " + record.fingerprint;
    std::string name = record.name;
    for (char& c : name)
      if (c == '\n' || c == '\r') c = ' ';
    if (!name.empty()) line += " " + name;
  }
  std::vector<std::string> extra;
  bool placed = false;
  for (std::string& existing : header.extra) {
    if (has_key(existing, frames_key)) continue;
    if (has_key(existing, key)) {
      if (!placed) extra.push_back(line);
      placed = true;
      continue;
    }
    extra.push_back(std::move(existing));
  }
  if (!placed) extra.push_back(line);
  // Step 2: the per-frame shells' hashes, a bounded number per line.
  for (std::size_t begin = 0; begin < record.shells.size(); begin += shells_per_line) {
    std::string shells = frames_key;
    for (std::size_t k = begin; k < std::min(record.shells.size(), begin + shells_per_line); ++k)
      shells += " " + std::to_string(record.shells[k].first) + ":" + hex64(record.shells[k].second);
    extra.push_back(std::move(shells));
  }
  header.extra = std::move(extra);
}

struct ReferenceStack::State {
  stack::Reader reader;
  const mesh::Topology& topology;
  std::vector<std::int64_t> times;
  shells::DescriptorEvaluator evaluator;
  shells::Descriptors descriptors;
  stack::Frame frame;
  std::vector<std::uint64_t> checksums;
  std::uint64_t last_shell_hash = 0;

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
  state.last_shell_hash = shell_hash(state.frame.positions);
  mesh::check_shell(state.topology, state.frame.positions, where);
  state.evaluator.evaluate(state.frame.positions, state.descriptors);
  reference_weights(state.topology, state.descriptors.lengths, state.descriptors.areas, where,
                    weights);
  if (positions) positions->swap(state.frame.positions);
  if (state.checksums.size() == state.times.size() && state.reader.next(state.frame))
    throw_bad_input(state.reader.name(), "more frames than the header lists");
}

std::uint64_t ReferenceStack::last_shell_hash() const {
  return state_->last_shell_hash;
}

std::string ReferenceStack::fingerprint() const {
  const std::vector<std::uint64_t>& sums = state_->checksums;
  return hex64(XXH3_64bits(sums.data(), sums.size() * sizeof(std::uint64_t)));
}

}  // namespace shellspline::lta
