#include "shells/descriptors.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "cl/element_shim.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/vector_clones.h"
#include "mesh/validate.h"
#include "stack/frame_pipeline.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_geometry.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::shells {

namespace {

// The CPU loops over elements (common/vector_clones.h).

/// ss_edge_descriptors on edges [begin, end), in blocks of two loops: the geometry, then the
/// arc tangents (5-10% faster than one long loop body on the elephant); the operations, hence
/// the bits, are those of ss_edge_descriptors.
SHELLSPLINE_VECTOR_CLONES
void edge_descriptor_range(std::size_t begin, std::size_t end, const double* x,
                           const element::uint* stencils, double* lengths, double* angles) {
  constexpr std::size_t block = 256;  // sines and cosines stay in L1
  double sines[block], cosines[block];
  for (std::size_t first = begin; first < end; first += block) {
    const std::size_t count = std::min(block, end - first);
    const element::uint* stencil = stencils + 4 * first;
    double* length = lengths + first;
    double* angle = angles + first;
    SHELLSPLINE_VECTOR_LOOP
    for (std::size_t b = 0; b < count; ++b)
      element::ss_edge_geometry(stencil + 4 * b, x, &length[b], &sines[b], &cosines[b]);
    SHELLSPLINE_VECTOR_LOOP
    for (std::size_t b = 0; b < count; ++b) {
      const double value = element::ss_atan2(sines[b], cosines[b]);
      angle[b] = stencil[4 * b + 3] == SS_NO_INDEX ? 0.0 : value;
    }
  }
}

SHELLSPLINE_VECTOR_CLONES
void face_area_range(element::uint begin, element::uint end, const double* x,
                     const element::uint* faces, double* areas) {
  SHELLSPLINE_VECTOR_LOOP
  for (element::uint f = begin; f < end; ++f) element::ss_face_area(f, x, faces, areas);
}

/// `angle` moved by the multiple of 2π that brings it nearest to `before`.
inline double unwrapped_angle(double angle, double before) {
  constexpr double two_pi = 2.0 * M_PI;
  const double change = before - angle;
  const double unwrapped = angle + two_pi * std::round(change / two_pi);
  return change > M_PI || change < -M_PI ? unwrapped : angle;
}

/// unwrap_angles, then `previous` = `angles`, in one pass over both.
SHELLSPLINE_VECTOR_CLONES
void unwrap_angles_in_turn(std::vector<double>& angles, std::vector<double>& previous) {
  double* angle = angles.data();
  double* before = previous.data();
  SHELLSPLINE_VECTOR_LOOP
  for (std::size_t e = 0; e < angles.size(); ++e) {
    angle[e] = unwrapped_angle(angle[e], before[e]);
    before[e] = angle[e];
  }
}

}  // namespace

struct DescriptorEvaluator::Device {
  opencl::Runtime& runtime;
  ::cl::Buffer stencils, faces, positions, lengths, angles, areas;
  ::cl::Kernel edge_kernel, face_kernel;
};

DescriptorEvaluator::DescriptorEvaluator(const mesh::Topology& topology, opencl::Runtime& runtime)
    : DescriptorEvaluator(topology, runtime, runtime.uses_opencl()) {}

DescriptorEvaluator::DescriptorEvaluator(const mesh::Topology& topology, opencl::Runtime& runtime,
                                         bool use_opencl)
    : topology_(topology) {
  if (!use_opencl) return;
  if (!runtime.uses_opencl())
    throw Error(ExitCode::device, "OpenCL", "descriptor kernels requested but no device is in use");
  opencl::guarded("setting up the descriptor kernels", [&] {
    device_ = std::unique_ptr<Device>(new Device{runtime, {}, {}, {}, {}, {}, {}, {}, {}});
    device_->stencils = opencl::upload(runtime, topology.bending_stencils);
    device_->faces = opencl::upload(runtime, topology.faces);
    device_->positions =
        opencl::allocate<double>(runtime, 3 * topology.vertex_count, CL_MEM_READ_ONLY);
    device_->lengths = opencl::allocate<double>(runtime, topology.edge_count(), CL_MEM_WRITE_ONLY);
    device_->angles = opencl::allocate<double>(runtime, topology.edge_count(), CL_MEM_WRITE_ONLY);
    device_->areas = opencl::allocate<double>(runtime, topology.face_count(), CL_MEM_WRITE_ONLY);
    device_->edge_kernel = runtime.kernel("descriptors", "edge_descriptors");
    device_->edge_kernel.setArg(0, device_->positions);
    device_->edge_kernel.setArg(1, device_->stencils);
    device_->edge_kernel.setArg(2, device_->lengths);
    device_->edge_kernel.setArg(3, device_->angles);
    device_->edge_kernel.setArg(4, static_cast<cl_uint>(topology.edge_count()));
    device_->face_kernel = runtime.kernel("descriptors", "face_areas");
    device_->face_kernel.setArg(0, device_->positions);
    device_->face_kernel.setArg(1, device_->faces);
    device_->face_kernel.setArg(2, device_->areas);
    device_->face_kernel.setArg(3, static_cast<cl_uint>(topology.face_count()));
  });
}

DescriptorEvaluator::~DescriptorEvaluator() = default;

void DescriptorEvaluator::evaluate(const std::vector<double>& positions, Descriptors& out) {
  const std::size_t edge_count = topology_.edge_count();
  const std::size_t face_count = topology_.face_count();
  out.lengths.resize(edge_count);
  out.angles.resize(edge_count);
  out.areas.resize(face_count);
  if (!device_) {
    parallel_for_ranges(edge_count, [&](std::size_t begin, std::size_t end) {
      edge_descriptor_range(begin, end, positions.data(), topology_.bending_stencils.data(),
                            out.lengths.data(), out.angles.data());
    });
    parallel_for_ranges(face_count, [&](std::size_t begin, std::size_t end) {
      face_area_range(static_cast<element::uint>(begin), static_cast<element::uint>(end),
                      positions.data(), topology_.faces.data(), out.areas.data());
    });
    return;
  }
  opencl::guarded("evaluating descriptors", [&] {
    ::cl::CommandQueue& queue = device_->runtime.queue();
    queue.enqueueWriteBuffer(device_->positions, CL_FALSE, 0, positions.size() * sizeof(double),
                             positions.data());
    opencl::enqueue_items(queue, device_->edge_kernel, edge_count);
    opencl::enqueue_items(queue, device_->face_kernel, face_count);
    queue.enqueueReadBuffer(device_->lengths, CL_FALSE, 0, edge_count * sizeof(double),
                            out.lengths.data());
    queue.enqueueReadBuffer(device_->angles, CL_FALSE, 0, edge_count * sizeof(double),
                            out.angles.data());
    queue.enqueueReadBuffer(device_->areas, CL_TRUE, 0, face_count * sizeof(double),
                            out.areas.data());
  });
}

SHELLSPLINE_VECTOR_CLONES
void unwrap_angles(std::vector<double>& angles, const std::vector<double>& previous) {
  double* angle = angles.data();
  const double* before = previous.data();
  SHELLSPLINE_VECTOR_LOOP
  for (std::size_t e = 0; e < angles.size(); ++e) angle[e] = unwrapped_angle(angle[e], before[e]);
}

void encode_lta_stack(stack::Reader& reader, OutputStream& output, opencl::Runtime& runtime) {
  reader.require_kind(stack::Kind::positions);
  stack::Header header = reader.header();
  header.kind = stack::Kind::lta;
  stack::Writer writer(output, std::move(header));
  const std::vector<stack::FrameTime>& frames = writer.header().frames;
  DescriptorEvaluator evaluator(reader.topology(), runtime);

  // Frames are independent: on the CPU path each thread encodes whole frames (no barriers
  // inside a frame); the OpenCL device takes one frame at a time. Unwrapping needs the
  // previous frame and runs in stack order as frames are written.
  stack::PipelineOptions options;
  options.workers = runtime.uses_opencl() ? 1 : parallel_thread_count();
  std::vector<double> previous_angles;
  options.ordered = [&](std::size_t index, stack::Frame& out) {
    if (index == 0)
      previous_angles = out.angles;
    else
      unwrap_angles_in_turn(out.angles, previous_angles);
  };
  const auto encode = [&](std::size_t index, stack::Frame& in, stack::Frame& out) {
    Descriptors descriptors;
    descriptors.lengths.swap(out.lengths);
    descriptors.angles.swap(out.angles);
    descriptors.areas.swap(out.areas);
    evaluator.evaluate(in.positions, descriptors);
    // The reader has checked that the positions are finite; triangles are checked from the
    // descriptors, which are computed anyway.
    mesh::check_triangles(reader.topology(), descriptors.lengths, descriptors.areas,
                          reader.name() + ": frame " + std::to_string(index));
    out.lengths.swap(descriptors.lengths);
    out.angles.swap(descriptors.angles);
    out.areas.swap(descriptors.areas);
    out.positions.clear();
    out.other.clear();
    if (frames[index].key) out.positions.swap(in.positions);
  };
  stack::transform_frames(reader, writer, encode, options);
  writer.finish();
}

}  // namespace shellspline::shells
