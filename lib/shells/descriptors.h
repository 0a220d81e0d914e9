#pragma once
/// \file
/// LΘA descriptors of a shell: edge lengths, signed dihedral angles, triangle areas
/// (paper, section 7), computed by the kernels of kernels/descriptors.cl or on the CPU.

#include <memory>
#include <vector>

#include "cl/runtime.h"
#include "common/byte_stream.h"
#include "mesh/topology.h"
#include "stack/frame_stack.h"

namespace shellspline::shells {

/// z = (L, Θ, A) of one shell.
struct Descriptors {
  std::vector<double> lengths;  ///< #E
  std::vector<double> angles;   ///< #E, 0 on boundary edges
  std::vector<double> areas;    ///< #F
};

/// Computes descriptors of shells with one connectivity, keeping device buffers between calls.
class DescriptorEvaluator {
 public:
  /// \param use_opencl run the OpenCL kernels (needs runtime.uses_opencl()) or the CPU path
  DescriptorEvaluator(const mesh::Topology& topology, opencl::Runtime& runtime, bool use_opencl);
  /// Uses OpenCL exactly when the runtime does.
  DescriptorEvaluator(const mesh::Topology& topology, opencl::Runtime& runtime);
  ~DescriptorEvaluator();
  DescriptorEvaluator(const DescriptorEvaluator&) = delete;
  DescriptorEvaluator& operator=(const DescriptorEvaluator&) = delete;

  /// \param positions #V*3;  \param out resized and overwritten
  /// Safe to call from several threads at once on the CPU path.
  void evaluate(const std::vector<double>& positions, Descriptors& out);

 private:
  struct Device;
  const mesh::Topology& topology_;
  std::unique_ptr<Device> device_;
};

/// Moves every angle by the multiple of 2π that brings it nearest to `previous` (same edge
/// order), so that angles followed along a sequence of shells never jump by 2π.
void unwrap_angles(std::vector<double>& angles, const std::vector<double>& previous);

/// `lta-encode`: writes every frame of a positions stack as an lta frame (lengths, angles
/// unwrapped over the frames, areas; keyframes keep their positions), reading, computing and
/// writing overlapped (stack/frame_pipeline.h).
/// \throw Error (exit 3) for a stack of another kind or a shell with a non-finite coordinate or
///        a degenerate triangle (naming the frame and face), (exit 5) for device failures.
void encode_lta_stack(stack::Reader& reader, OutputStream& output, opencl::Runtime& runtime);

}  // namespace shellspline::shells
