#include "lta/spline_system.h"

#include <algorithm>

#include "cl/element_shim.h"
#include "common/error.h"
#include "common/parallel.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "lta_spline.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::lta {
namespace {

/// Grids longer than this are rejected: 2^24 frames is days of animation at 60 frames/s.
constexpr std::int64_t max_grid_frames = std::int64_t{1} << 24;
/// Scratch arrays of the element function, per descriptor and frame.
constexpr std::size_t scratch_arrays = 6;
/// Descriptors per OpenCL launch: bounds the device buffers to a few hundred MB for long grids.
constexpr std::size_t max_chunk_values = std::size_t{1} << 22;

std::string time_text(std::int64_t time) {
  return std::to_string(time);
}

}  // namespace

std::string to_string(BoundaryCondition boundary) {
  switch (boundary) {
    case BoundaryCondition::natural:
      return "natural";
    case BoundaryCondition::periodic:
      return "periodic";
    case BoundaryCondition::hermite:
      return "hermite";
  }
  return "natural";
}

BoundaryCondition parse_boundary_condition(const std::string& word) {
  if (word == "natural") return BoundaryCondition::natural;
  if (word == "periodic") return BoundaryCondition::periodic;
  if (word == "hermite") return BoundaryCondition::hermite;
  throw Error(ExitCode::usage, "--bc", "'" + word + "' is not one of natural, periodic, hermite");
}

SplineGrid make_spline_grid(const std::vector<std::int64_t>& key_times, BoundaryCondition boundary,
                            std::optional<std::int64_t> period) {
  // Step 1: keyframe times must be strictly increasing (and inside the period).
  if (key_times.empty()) throw_bad_input("keyframes", "the stack has no keyframe");
  for (std::size_t j = 1; j < key_times.size(); ++j)
    if (key_times[j] <= key_times[j - 1])
      throw_bad_input("keyframes",
                      "keyframe time " + time_text(key_times[j]) +
                          (key_times[j] == key_times[j - 1]
                               ? " repeats"
                               : " comes after a later time " + time_text(key_times[j - 1])));
  SplineGrid grid;
  grid.boundary = boundary;
  if (boundary == BoundaryCondition::periodic) {
    if (!period || *period <= 0)
      throw Error(ExitCode::usage, "--period", "a periodic spline needs a positive --period P");
    if (*period > max_grid_frames)
      throw_bad_input("--period", "period " + time_text(*period) + " is larger than " +
                                      time_text(max_grid_frames) + " frames");
    for (const std::int64_t time : key_times)
      if (time < 0 || time >= *period)
        throw_bad_input("keyframes", "keyframe time " + time_text(time) +
                                         " is outside the period 0.." + time_text(*period - 1));
    grid.first_time = 0;
    grid.frame_count = static_cast<std::size_t>(*period);
  } else {
    const std::int64_t span = key_times.back() - key_times.front();
    if (span < 0 || span >= max_grid_frames)
      throw_bad_input("keyframes", "times " + time_text(key_times.front()) + ".." +
                                       time_text(key_times.back()) + " span more than " +
                                       time_text(max_grid_frames) + " frames");
    grid.first_time = key_times.front();
    grid.frame_count = static_cast<std::size_t>(span) + 1;
  }

  // Step 2: mark the keyframes on the grid.
  grid.is_key.assign(grid.frame_count, 0);
  for (const std::int64_t time : key_times) {
    const auto frame = static_cast<std::size_t>(time - grid.first_time);
    grid.is_key[frame] = 1;
    grid.key_frames.push_back(frame);
  }

  // Step 3: Hermite conditions prescribe the shells at first, first+1, last-1 and last.
  if (boundary == BoundaryCondition::hermite) {
    const std::size_t last = grid.frame_count - 1;
    for (const std::size_t frame : {std::size_t{0}, std::min<std::size_t>(1, last),
                                    last - std::min<std::size_t>(1, last), last})
      if (!grid.is_key[frame])
        throw_bad_input("keyframes",
                        "Hermite conditions need keyframes at times " + time_text(grid.time(0)) +
                            ", " + time_text(grid.time(std::min<std::size_t>(1, last))) + ", " +
                            time_text(grid.time(last - std::min<std::size_t>(1, last))) + " and " +
                            time_text(grid.time(last)) + "; there is none at " +
                            time_text(grid.time(frame)));
  }
  return grid;
}

struct DescriptorSplineSolver::Device {
  opencl::Runtime& runtime;
  ::cl::Kernel kernel;
  ::cl::Buffer is_key;
};

DescriptorSplineSolver::DescriptorSplineSolver(const SplineGrid& grid, opencl::Runtime& runtime,
                                               bool use_opencl)
    : grid_(grid) {
  if (!use_opencl) return;
  if (!runtime.uses_opencl())
    throw Error(ExitCode::device, "OpenCL", "spline kernels requested but no device is in use");
  opencl::guarded("setting up the spline kernel", [&] {
    device_ = std::unique_ptr<Device>(new Device{runtime,
                                                 runtime.kernel("lta_spline", "lta_spline_solve"),
                                                 opencl::upload(runtime, grid.is_key)});
  });
}

DescriptorSplineSolver::~DescriptorSplineSolver() = default;

void DescriptorSplineSolver::solve(std::size_t count, const std::vector<double>& weights,
                                   std::vector<double>& values) {
  const std::size_t n = grid_.frame_count;
  if (weights.size() != n * count || values.size() != n * count)
    throw Error(ExitCode::other, "spline solve", "weights or values do not match the grid");
  const auto frames = static_cast<element::uint>(n);
  const element::uint periodic = grid_.periodic() ? 1 : 0;

  // CPU path: each descriptor's column is copied out, solved with the element function on a
  // contiguous private scratch (count = 1), and copied back.
  if (!device_) {
    const std::size_t chunk = 256;
    const std::size_t chunks = (count + chunk - 1) / chunk;
    parallel_for(chunks, [&](std::size_t c) {
      std::vector<double> w(n), z(n), scratch(scratch_arrays * n);
      for (std::size_t d = c * chunk; d < std::min(count, (c + 1) * chunk); ++d) {
        for (std::size_t k = 0; k < n; ++k) {
          w[k] = weights[k * count + d];
          z[k] = values[k * count + d];
        }
        element::ss_lta_spline_solve(0, 1, frames, periodic, grid_.is_key.data(), w.data(),
                                     z.data(), scratch.data());
        for (std::size_t k = 0; k < n; ++k)
          if (!grid_.is_key[k]) values[k * count + d] = z[k];
      }
    });
    return;
  }

  // OpenCL path: chunks of descriptors, repacked frame-major with the chunk's stride.
  const std::size_t chunk = std::max<std::size_t>(64, max_chunk_values / (n * scratch_arrays));
  opencl::guarded("solving the spline systems", [&] {
    opencl::Runtime& runtime = device_->runtime;
    ::cl::CommandQueue& queue = runtime.queue();
    const std::size_t capacity = std::min(chunk, count);
    ::cl::Buffer weight_buffer = opencl::allocate<double>(runtime, n * capacity, CL_MEM_READ_ONLY);
    ::cl::Buffer value_buffer = opencl::allocate<double>(runtime, n * capacity);
    ::cl::Buffer scratch_buffer = opencl::allocate<double>(runtime, scratch_arrays * n * capacity);
    std::vector<double> packed_weights(n * capacity), packed_values(n * capacity);
    for (std::size_t begin = 0; begin < count; begin += capacity) {
      const std::size_t size = std::min(capacity, count - begin);
      for (std::size_t k = 0; k < n; ++k) {
        std::copy_n(weights.begin() + static_cast<std::ptrdiff_t>(k * count + begin), size,
                    packed_weights.begin() + static_cast<std::ptrdiff_t>(k * size));
        std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(k * count + begin), size,
                    packed_values.begin() + static_cast<std::ptrdiff_t>(k * size));
      }
      queue.enqueueWriteBuffer(weight_buffer, CL_FALSE, 0, n * size * sizeof(double),
                               packed_weights.data());
      queue.enqueueWriteBuffer(value_buffer, CL_FALSE, 0, n * size * sizeof(double),
                               packed_values.data());
      ::cl::Kernel& kernel = device_->kernel;
      kernel.setArg(0, static_cast<cl_uint>(size));
      kernel.setArg(1, static_cast<cl_uint>(frames));
      kernel.setArg(2, static_cast<cl_uint>(periodic));
      kernel.setArg(3, device_->is_key);
      kernel.setArg(4, weight_buffer);
      kernel.setArg(5, value_buffer);
      kernel.setArg(6, scratch_buffer);
      opencl::enqueue_items(queue, kernel, size);
      queue.enqueueReadBuffer(value_buffer, CL_TRUE, 0, n * size * sizeof(double),
                              packed_values.data());
      for (std::size_t k = 0; k < n; ++k)
        if (!grid_.is_key[k])
          std::copy_n(packed_values.begin() + static_cast<std::ptrdiff_t>(k * size), size,
                      values.begin() + static_cast<std::ptrdiff_t>(k * count + begin));
    }
  });
}

std::vector<double> constant_reference_interpolation(const SplineGrid& grid) {
  // One "descriptor" per keyframe, with value 1 at that keyframe and 0 at the others: its
  // spline is column j of G. Unit weights: a constant reference scales out of every system.
  const std::size_t n = grid.frame_count;
  const std::size_t keys = grid.key_frames.size();
  std::vector<double> weights(n * keys, 1.0), values(n * keys, 0.0),
      scratch(scratch_arrays * n * keys);
  for (std::size_t j = 0; j < keys; ++j) values[grid.key_frames[j] * keys + j] = 1.0;
  for (std::size_t j = 0; j < keys; ++j)
    element::ss_lta_spline_solve(static_cast<element::uint>(j), static_cast<element::uint>(keys),
                                 static_cast<element::uint>(n), grid.periodic() ? 1 : 0,
                                 grid.is_key.data(), weights.data(), values.data(), scratch.data());
  return values;  // frame-major with stride #keys: exactly G row-major
}

}  // namespace shellspline::lta
