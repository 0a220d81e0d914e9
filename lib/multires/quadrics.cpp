#include "multires/quadrics.h"

#include <limits>

#include "cl/element_shim.h"
#include "common/error.h"
#include "common/parallel.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_quadric.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::multires {

VertexFaces vertex_face_adjacency(const mesh::Topology& topology) {
  VertexFaces adjacency;
  adjacency.offsets.assign(topology.vertex_count + 1, 0);
  for (const std::uint32_t v : topology.faces) ++adjacency.offsets[v + 1];
  for (std::size_t v = 0; v < topology.vertex_count; ++v)
    adjacency.offsets[v + 1] += adjacency.offsets[v];
  adjacency.faces.resize(topology.faces.size());
  std::vector<std::uint32_t> fill(adjacency.offsets.begin(), adjacency.offsets.end() - 1);
  for (std::size_t corner = 0; corner < topology.faces.size(); ++corner)
    adjacency.faces[fill[topology.faces[corner]]++] = static_cast<std::uint32_t>(corner / 3);
  return adjacency;
}

std::vector<std::uint32_t> boundary_side_masks(const mesh::Topology& topology) {
  std::vector<std::uint32_t> masks(topology.face_count(), 0);
  for (std::size_t f = 0; f < topology.face_count(); ++f)
    for (std::uint32_t s = 0; s < 3; ++s)
      if (topology.is_boundary_edge(topology.face_edges[3 * f + s])) masks[f] |= 1u << s;
  return masks;
}

std::vector<double> vertex_quadrics(const mesh::Topology& topology,
                                    const std::vector<std::vector<double>>& poses,
                                    double boundary_weight, opencl::Runtime& runtime,
                                    bool use_opencl) {
  const std::size_t vertex_count = topology.vertex_count;
  const std::size_t shell_count = poses.size();
  const VertexFaces adjacency = vertex_face_adjacency(topology);
  const std::vector<std::uint32_t> sides = boundary_side_masks(topology);
  std::vector<double> quadrics(shell_count * vertex_count * quadric_size);
  if (!use_opencl) {
    for (std::size_t s = 0; s < shell_count; ++s)
      parallel_for(vertex_count, [&](std::size_t v) {
        element::ss_vertex_quadric(static_cast<element::uint>(v), poses[s].data(),
                                   topology.faces.data(), adjacency.offsets.data(),
                                   adjacency.faces.data(), sides.data(), boundary_weight,
                                   quadrics.data() + s * vertex_count * quadric_size);
      });
    return quadrics;
  }
  if (!runtime.uses_opencl())
    throw Error(ExitCode::device, "OpenCL", "quadric kernels requested but no device is in use");
  if (vertex_count * shell_count >= std::numeric_limits<cl_uint>::max())
    throw Error(ExitCode::device, "OpenCL", "too many vertices times shells for one kernel launch");
  opencl::guarded("computing vertex quadrics", [&] {
    std::vector<double> all_positions;
    all_positions.reserve(shell_count * 3 * vertex_count);
    for (const std::vector<double>& pose : poses)
      all_positions.insert(all_positions.end(), pose.begin(), pose.end());
    const ::cl::Buffer positions = opencl::upload(runtime, all_positions);
    const ::cl::Buffer faces = opencl::upload(runtime, topology.faces);
    const ::cl::Buffer offsets = opencl::upload(runtime, adjacency.offsets);
    const ::cl::Buffer vertex_faces = opencl::upload(runtime, adjacency.faces);
    const ::cl::Buffer boundary_sides = opencl::upload(runtime, sides);
    const ::cl::Buffer out = opencl::allocate<double>(runtime, quadrics.size(), CL_MEM_WRITE_ONLY);
    ::cl::Kernel kernel = runtime.kernel("quadrics", "vertex_quadrics");
    kernel.setArg(0, positions);
    kernel.setArg(1, faces);
    kernel.setArg(2, offsets);
    kernel.setArg(3, vertex_faces);
    kernel.setArg(4, boundary_sides);
    kernel.setArg(5, boundary_weight);
    kernel.setArg(6, static_cast<cl_uint>(vertex_count));
    kernel.setArg(7, static_cast<cl_uint>(shell_count));
    kernel.setArg(8, out);
    ::cl::CommandQueue& queue = runtime.queue();
    opencl::enqueue_items(queue, kernel, vertex_count * shell_count);
    queue.enqueueReadBuffer(out, CL_TRUE, 0, quadrics.size() * sizeof(double), quadrics.data());
  });
  return quadrics;
}

}  // namespace shellspline::multires
