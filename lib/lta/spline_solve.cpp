#include "lta/spline_solve.h"

#include <unistd.h>

#include <algorithm>

#include "cl/runtime.h"
#include "common/error.h"
#include "lta/reference.h"

namespace shellspline::lta {
namespace {

/// The descriptors of one frame laid out as one vector: lengths, angles, areas.
struct DescriptorLayout {
  std::size_t edges = 0;
  std::size_t faces = 0;
  std::size_t count() const { return 2 * edges + faces; }
  std::size_t angles_begin() const { return edges; }
  std::size_t areas_begin() const { return 2 * edges; }
};

std::uint64_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page_size <= 0) return std::uint64_t{1} << 40;
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page_size);
}

/// Counts the non-positive lengths and areas of a computed frame.
void count_nonpositive(const stack::Frame& frame, std::int64_t time, SplineSolveSummary& summary) {
  const auto lengths = static_cast<std::size_t>(std::count_if(
      frame.lengths.begin(), frame.lengths.end(), [](double l) { return !(l > 0.0); }));
  const auto areas = static_cast<std::size_t>(
      std::count_if(frame.areas.begin(), frame.areas.end(), [](double a) { return !(a > 0.0); }));
  summary.nonpositive_lengths += lengths;
  summary.nonpositive_areas += areas;
  if (lengths + areas > 0) summary.frames_with_nonpositive.push_back(time);
}

/// Boundary edges have no dihedral angle: their slots stay exactly 0.
void clear_boundary_angles(const mesh::Topology& topology, std::vector<double>& angles) {
  for (std::size_t e = 0; e < topology.edge_count(); ++e)
    if (topology.is_boundary_edge(e)) angles[e] = 0.0;
}

}  // namespace

SplineSolveSummary solve_lta_spline(stack::Reader& keys, const SplineSolveOptions& options,
                                    OutputStream& output) {
  keys.require_kind(stack::Kind::lta);
  const stack::Header& input_header = keys.header();
  const mesh::Topology& topology = keys.topology();
  const DescriptorLayout layout{topology.edge_count(), topology.face_count()};

  // Step 1: the keyframes (non-key frames are ignored) and the grid they sit on.
  SplineSolveSummary summary;
  summary.boundary = options.boundary.value_or(input_header.period ? BoundaryCondition::periodic
                                                                   : BoundaryCondition::natural);
  std::vector<stack::Frame> key_frames;
  std::vector<std::int64_t> key_times;
  stack::Frame frame;
  while (keys.next(frame)) {
    const stack::FrameTime& time = input_header.frames[keys.frames_read() - 1];
    if (!time.key) {
      ++summary.skipped_frames;
      continue;
    }
    key_frames.push_back(frame);
    key_times.push_back(time.time);
  }
  const SplineGrid grid = make_spline_grid(key_times, summary.boundary,
                                           options.period ? options.period : input_header.period);
  const std::size_t n = grid.frame_count;
  const bool per_frame_reference = options.reference != "first";
  const std::uint64_t bytes_needed = (per_frame_reference ? 3 : 1) * sizeof(double) *
                                     static_cast<std::uint64_t>(n) * layout.count();
  if (bytes_needed > physical_memory_bytes() / 2)
    throw_bad_input(keys.name(), std::to_string(n) + " frames of " +
                                     std::to_string(layout.count()) +
                                     " descriptors do not fit in memory");

  // Step 2: the output header: every grid frame, keyframes flagged, with the parameters and
  // the reference recorded for lta-reconstruct.
  stack::Header header = input_header;
  header.frames.clear();
  for (std::size_t k = 0; k < n; ++k) header.frames.push_back({grid.time(k), grid.is_key[k] != 0});
  header.period =
      grid.periodic() ? std::optional<std::int64_t>(static_cast<std::int64_t>(n)) : std::nullopt;
  record_parameters(header, options.parameters);
  ReferenceRecord record;
  std::vector<double> values;  // per-frame reference: #frames by #descriptors, frame-major
  if (per_frame_reference) {
    // Step 3a: each descriptor's weights on every frame from its reference shell, then one
    // banded system per descriptor.
    std::vector<std::int64_t> times;
    for (std::size_t k = 0; k < n; ++k) times.push_back(grid.time(k));
    ReferenceStack reference(options.reference, topology, times);
    std::vector<double> weights(n * layout.count());
    ReferenceWeights frame_weights;
    for (std::size_t k = 0; k < n; ++k) {
      reference.next(frame_weights);
      record.shells.emplace_back(grid.time(k), reference.last_shell_hash());
      double* row = weights.data() + k * layout.count();
      std::copy(frame_weights.lengths.begin(), frame_weights.lengths.end(), row);
      std::copy(frame_weights.angles.begin(), frame_weights.angles.end(),
                row + layout.angles_begin());
      std::copy(frame_weights.areas.begin(), frame_weights.areas.end(), row + layout.areas_begin());
      // Boundary angles have no term; any positive weight solves their all-zero spline.
      for (std::size_t e = 0; e < layout.edges; ++e)
        if (topology.is_boundary_edge(e)) row[layout.angles_begin() + e] = 1.0;
    }
    record.constant = false;
    record.fingerprint = reference.fingerprint();
    record.name = reference.name();
    values.assign(n * layout.count(), 0.0);
    for (std::size_t j = 0; j < grid.key_frames.size(); ++j) {
      double* row = values.data() + grid.key_frames[j] * layout.count();
      std::copy(key_frames[j].lengths.begin(), key_frames[j].lengths.end(), row);
      std::copy(key_frames[j].angles.begin(), key_frames[j].angles.end(),
                row + layout.angles_begin());
      std::copy(key_frames[j].areas.begin(), key_frames[j].areas.end(), row + layout.areas_begin());
    }
    opencl::Runtime& runtime = opencl::Runtime::instance();
    DescriptorSplineSolver solver(grid, runtime, runtime.uses_opencl());
    solver.solve(layout.count(), weights, values);
  } else {
    // Step 3a, constant reference: the first keyframe; its time and a hash of its
    // lengths and areas let lta-reconstruct find it in another stack (a split spline's piece
    // may not hold it) and check that it is the same.
    record.time = grid.time(grid.key_frames.front());
    record.descriptors = descriptor_hash(key_frames.front().lengths, key_frames.front().areas);
  }
  write_reference_record(header, record);

  // Step 3b / 4: write the frames; with a constant reference each one is a fixed combination
  // of the keyframes (one interpolation matrix for every descriptor).
  const std::vector<double> interpolation =
      per_frame_reference ? std::vector<double>() : constant_reference_interpolation(grid);
  const std::size_t key_count = grid.key_frames.size();
  stack::Writer writer(output, header);
  std::size_t next_key = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (grid.is_key[k]) {
      writer.write(key_frames[next_key++]);
      continue;
    }
    frame.clear();
    if (per_frame_reference) {
      const double* row = values.data() + k * layout.count();
      frame.lengths.assign(row, row + layout.edges);
      frame.angles.assign(row + layout.angles_begin(), row + layout.areas_begin());
      frame.areas.assign(row + layout.areas_begin(), row + layout.count());
    } else {
      frame.lengths.assign(layout.edges, 0.0);
      frame.angles.assign(layout.edges, 0.0);
      frame.areas.assign(layout.faces, 0.0);
      for (std::size_t j = 0; j < key_count; ++j) {
        const double g = interpolation[k * key_count + j];
        const stack::Frame& key = key_frames[j];
        for (std::size_t e = 0; e < layout.edges; ++e) {
          frame.lengths[e] += g * key.lengths[e];
          frame.angles[e] += g * key.angles[e];
        }
        for (std::size_t t = 0; t < layout.faces; ++t) frame.areas[t] += g * key.areas[t];
      }
    }
    clear_boundary_angles(topology, frame.angles);
    count_nonpositive(frame, grid.time(k), summary);
    writer.write(frame);
  }
  writer.finish();
  summary.frames = n;
  summary.keyframes = key_count;
  return summary;
}

}  // namespace shellspline::lta
