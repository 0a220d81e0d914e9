#include "shells/shell_energy.h"

#include <algorithm>
#include <limits>

#include "cl/element_shim.h"
#include "common/error.h"
#include "common/parallel.h"
#include "solve/reduction.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_shell_energy.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::shells {
namespace {

using Index = std::uint32_t;
constexpr Index none = mesh::no_index;

/// Sorted neighbour lists (each vertex included in its own list) of the pairs that share an
/// edge stencil, i.e. edges plus the (k, l) pairs of interior edges.
std::vector<std::vector<Index>> stencil_adjacency(const mesh::Topology& topology) {
  std::vector<std::vector<Index>> adjacent(topology.vertex_count);
  for (std::size_t v = 0; v < topology.vertex_count; ++v)
    adjacent[v].push_back(static_cast<Index>(v));
  for (std::size_t e = 0; e < topology.edge_count(); ++e) {
    const Index* stencil = &topology.bending_stencils[4 * e];
    const int count = stencil[3] == none ? 3 : 4;
    for (int p = 0; p < count; ++p)
      for (int q = 0; q < count; ++q)
        if (p != q) adjacent[stencil[q]].push_back(stencil[p]);
  }
  for (auto& list : adjacent) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  return adjacent;
}

/// A compressed n x n matrix with zero values from column starts and row indices.
Eigen::SparseMatrix<double> make_pattern(const std::vector<std::uint32_t>& outer,
                                         const std::vector<int>& inner) {
  const auto n = static_cast<Eigen::Index>(outer.size() - 1);
  Eigen::SparseMatrix<double> matrix(n, n);
  matrix.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  for (std::size_t c = 0; c < outer.size(); ++c)
    matrix.outerIndexPtr()[c] = static_cast<int>(outer[c]);
  std::copy(inner.begin(), inner.end(), matrix.innerIndexPtr());
  std::fill(matrix.valuePtr(), matrix.valuePtr() + inner.size(), 0.0);
  return matrix;
}

/// Greedy colouring: elements sharing a vertex get different colours. Returns the elements
/// sorted by colour (in element order within a colour) and the colour starts.
void colour_elements(std::size_t vertex_count, std::size_t element_count, int stride,
                     const std::vector<Index>& element_vertices, std::vector<Index>& order,
                     std::vector<std::size_t>& colour_start) {
  std::vector<std::vector<Index>> colours_at(vertex_count);
  std::vector<Index> colour(element_count);
  std::vector<std::size_t> seen;  // seen[c] = element + 1 that last saw colour c as taken
  std::size_t colour_count = 0;
  for (std::size_t e = 0; e < element_count; ++e) {
    for (int p = 0; p < stride; ++p) {
      const Index v = element_vertices[stride * e + p];
      if (v == none) continue;
      for (const Index c : colours_at[v]) seen[c] = e + 1;
    }
    Index chosen = 0;
    while (chosen < colour_count && seen[chosen] == e + 1) ++chosen;
    if (chosen == colour_count) {
      ++colour_count;
      seen.push_back(0);
    }
    colour[e] = chosen;
    for (int p = 0; p < stride; ++p) {
      const Index v = element_vertices[stride * e + p];
      if (v != none) colours_at[v].push_back(chosen);
    }
  }
  colour_start.assign(colour_count + 1, 0);
  for (std::size_t e = 0; e < element_count; ++e) ++colour_start[colour[e] + 1];
  for (std::size_t c = 0; c < colour_count; ++c) colour_start[c + 1] += colour_start[c];
  order.resize(element_count);
  std::vector<std::size_t> next(colour_start.begin(), colour_start.end() - 1);
  for (std::size_t e = 0; e < element_count; ++e) order[next[colour[e]]++] = static_cast<Index>(e);
}

/// Ranks of the local blocks (p, q) of one element in the block columns (see ss_scatter_element).
void element_ranks(const Index* vertex, int count, const std::vector<std::vector<Index>>& adjacent,
                   Index* rank_lower, Index* rank_full) {
  for (int p = 0; p < 4; ++p)
    for (int q = 0; q < 4; ++q) {
      rank_lower[4 * p + q] = none;
      rank_full[4 * p + q] = none;
      if (p >= count || q >= count) continue;
      const std::vector<Index>& column = adjacent[vertex[q]];
      const auto row = std::lower_bound(column.begin(), column.end(), vertex[p]);
      const auto diagonal = std::lower_bound(column.begin(), column.end(), vertex[q]);
      rank_full[4 * p + q] = static_cast<Index>(row - column.begin());
      if (vertex[p] > vertex[q]) rank_lower[4 * p + q] = static_cast<Index>(row - diagonal - 1);
    }
}

}  // namespace

struct DiscreteShellsEnergy::Device {
  opencl::Runtime& runtime;
  std::mutex mutex;
  ::cl::Buffer stencils, faces, edge_order, face_order, edge_rank_lower, edge_rank_full,
      face_rank_lower, face_rank_full, outer_lower, outer_full, s, t, gradient_1, gradient_2,
      hessian_11, hessian_22, hessian_12, element_values;
  ::cl::Kernel edge_kernel, face_kernel;
};

DiscreteShellsEnergy::DiscreteShellsEnergy(const mesh::Topology& topology,
                                           const ShellParameters& parameters,
                                           opencl::Runtime& runtime)
    : DiscreteShellsEnergy(topology, parameters, runtime, runtime.uses_opencl()) {}

DiscreteShellsEnergy::DiscreteShellsEnergy(const mesh::Topology& topology,
                                           const ShellParameters& parameters,
                                           opencl::Runtime& runtime, bool use_opencl)
    : topology_(topology), parameters_(parameters) {
  const std::size_t vertex_count = topology.vertex_count;
  const std::size_t edge_count = topology.edge_count();
  const std::size_t face_count = topology.face_count();

  // Step 1: the block patterns, column by column (3 columns per vertex).
  const std::vector<std::vector<Index>> adjacent = stencil_adjacency(topology);
  outer_lower_.assign(3 * vertex_count + 1, 0);
  outer_full_.assign(3 * vertex_count + 1, 0);
  std::vector<int> inner_lower, inner_full;
  for (std::size_t b = 0; b < vertex_count; ++b) {
    const std::vector<Index>& column = adjacent[b];
    for (int beta = 0; beta < 3; ++beta) {
      const std::size_t c = 3 * b + beta;
      for (int alpha = beta; alpha < 3; ++alpha)
        inner_lower.push_back(static_cast<int>(3 * b + alpha));
      for (const Index a : column) {
        for (int alpha = 0; alpha < 3; ++alpha) {
          inner_full.push_back(static_cast<int>(3 * a + alpha));
          if (a > b) inner_lower.push_back(static_cast<int>(3 * a + alpha));
        }
      }
      if (inner_full.size() >= std::numeric_limits<Index>::max() / 2)
        throw_bad_input("discrete-shells energy",
                        "the mesh is too large for 32-bit matrix indices");
      outer_lower_[c + 1] = static_cast<Index>(inner_lower.size());
      outer_full_[c + 1] = static_cast<Index>(inner_full.size());
    }
  }
  lower_pattern_ = make_pattern(outer_lower_, inner_lower);
  full_pattern_ = make_pattern(outer_full_, inner_full);

  // Step 2: where each element's local blocks go.
  edge_rank_lower_.resize(16 * edge_count);
  edge_rank_full_.resize(16 * edge_count);
  for (std::size_t e = 0; e < edge_count; ++e) {
    const Index* stencil = &topology.bending_stencils[4 * e];
    element_ranks(stencil, stencil[3] == none ? 3 : 4, adjacent, &edge_rank_lower_[16 * e],
                  &edge_rank_full_[16 * e]);
  }
  face_rank_lower_.resize(16 * face_count);
  face_rank_full_.resize(16 * face_count);
  for (std::size_t f = 0; f < face_count; ++f)
    element_ranks(&topology.faces[3 * f], 3, adjacent, &face_rank_lower_[16 * f],
                  &face_rank_full_[16 * f]);

  // Step 3: colourings, so that concurrent elements never add into the same entry.
  colour_elements(vertex_count, edge_count, 4, topology.bending_stencils, edge_order_,
                  edge_colour_start_);
  colour_elements(vertex_count, face_count, 3, topology.faces, face_order_, face_colour_start_);

  // Step 4: device buffers and kernels, kept for every evaluation.
  if (!use_opencl) return;
  if (!runtime.uses_opencl())
    throw Error(ExitCode::device, "OpenCL", "energy kernels requested but no device is in use");
  opencl::guarded("setting up the energy kernels", [&] {
    device_ = std::unique_ptr<Device>(new Device{runtime, {}, {}, {}, {}, {}, {}, {}, {}, {}, {},
                                                 {},      {}, {}, {}, {}, {}, {}, {}, {}, {}, {}});
    Device& d = *device_;
    d.stencils = opencl::upload(runtime, topology.bending_stencils);
    d.faces = opencl::upload(runtime, topology.faces);
    d.edge_order = opencl::upload(runtime, edge_order_);
    d.face_order = opencl::upload(runtime, face_order_);
    d.edge_rank_lower = opencl::upload(runtime, edge_rank_lower_);
    d.edge_rank_full = opencl::upload(runtime, edge_rank_full_);
    d.face_rank_lower = opencl::upload(runtime, face_rank_lower_);
    d.face_rank_full = opencl::upload(runtime, face_rank_full_);
    d.outer_lower = opencl::upload(runtime, outer_lower_);
    d.outer_full = opencl::upload(runtime, outer_full_);
    d.s = opencl::allocate<double>(runtime, 3 * vertex_count, CL_MEM_READ_ONLY);
    d.t = opencl::allocate<double>(runtime, 3 * vertex_count, CL_MEM_READ_ONLY);
    d.gradient_1 = opencl::allocate<double>(runtime, 3 * vertex_count);
    d.gradient_2 = opencl::allocate<double>(runtime, 3 * vertex_count);
    d.hessian_11 = opencl::allocate<double>(runtime, inner_lower.size());
    d.hessian_22 = opencl::allocate<double>(runtime, inner_lower.size());
    d.hessian_12 = opencl::allocate<double>(runtime, inner_full.size());
    d.element_values = opencl::allocate<double>(runtime, edge_count + face_count);
    d.edge_kernel = runtime.kernel("shell_energy", "shell_edge_terms");
    d.face_kernel = runtime.kernel("shell_energy", "shell_face_terms");
    const auto set_common = [&](::cl::Kernel& kernel, const ::cl::Buffer& elements,
                                const ::cl::Buffer& order, const ::cl::Buffer& rank_lower,
                                const ::cl::Buffer& rank_full) {
      kernel.setArg(0, d.s);
      kernel.setArg(1, d.t);
      kernel.setArg(2, elements);
      kernel.setArg(3, order);
      kernel.setArg(8, rank_lower);
      kernel.setArg(9, rank_full);
      kernel.setArg(10, d.outer_lower);
      kernel.setArg(11, d.outer_full);
      kernel.setArg(12, d.gradient_1);
      kernel.setArg(13, d.gradient_2);
      kernel.setArg(14, d.hessian_11);
      kernel.setArg(15, d.hessian_22);
      kernel.setArg(16, d.hessian_12);
      kernel.setArg(17, d.element_values);
    };
    set_common(d.edge_kernel, d.stencils, d.edge_order, d.edge_rank_lower, d.edge_rank_full);
    set_common(d.face_kernel, d.faces, d.face_order, d.face_rank_lower, d.face_rank_full);
    d.edge_kernel.setArg(6, parameters.mu);
    d.face_kernel.setArg(6, parameters.lambda);
    d.edge_kernel.setArg(18, static_cast<cl_uint>(0));
    d.face_kernel.setArg(18, static_cast<cl_uint>(edge_count));
    d.edge_kernel.setArg(19, parameters.eta);
    d.face_kernel.setArg(19, 0.0);
  });
}

DiscreteShellsEnergy::~DiscreteShellsEnergy() = default;

double DiscreteShellsEnergy::value(const Eigen::VectorXd& s, const Eigen::VectorXd& t) const {
  EnergyEvaluation evaluation;
  evaluate(s, t, part_value, evaluation);
  return evaluation.value;
}

void DiscreteShellsEnergy::evaluate(const Eigen::VectorXd& s, const Eigen::VectorXd& t,
                                    unsigned parts, EnergyEvaluation& out) const {
  const std::size_t n = dimension();
  if (static_cast<std::size_t>(s.size()) != n || static_cast<std::size_t>(t.size()) != n)
    throw Error(ExitCode::other, "discrete-shells energy", "shell of the wrong size");
  // Step 1: outputs with their patterns, zeroed.
  if (parts & part_gradient_1) out.gradient_1.setZero(static_cast<Eigen::Index>(n));
  if (parts & part_gradient_2) out.gradient_2.setZero(static_cast<Eigen::Index>(n));
  if (parts & part_hessian_11) reset_to_pattern(out.hessian_11, lower_pattern_);
  if (parts & part_hessian_22) reset_to_pattern(out.hessian_22, lower_pattern_);
  if (parts & part_hessian_12) reset_to_pattern(out.hessian_12, full_pattern_);
  const std::size_t element_count = topology_.edge_count() + topology_.face_count();
  out.scratch.resize(element_count);
  // Step 2: element terms, colour by colour.
  if (device_)
    evaluate_opencl(s, t, parts, out, out.scratch.data());
  else
    evaluate_cpu(s.data(), t.data(), parts, out, out.scratch.data());
  // Step 3: the value, summed in a fixed order.
  if (parts & part_value) out.value = solve::deterministic_sum(out.scratch.data(), element_count);
}

void DiscreteShellsEnergy::evaluate_cpu(const double* s, const double* t, unsigned parts,
                                        EnergyEvaluation& out, double* element_values) const {
  const auto want = static_cast<element::uint>(parts | part_value);
  double* g1 = (parts & part_gradient_1) ? out.gradient_1.data() : nullptr;
  double* g2 = (parts & part_gradient_2) ? out.gradient_2.data() : nullptr;
  double* h11 = (parts & part_hessian_11) ? out.hessian_11.valuePtr() : nullptr;
  double* h22 = (parts & part_hessian_22) ? out.hessian_22.valuePtr() : nullptr;
  double* h12 = (parts & part_hessian_12) ? out.hessian_12.valuePtr() : nullptr;
  const ShellParameters& w = parameters_;
  const std::size_t edge_count = topology_.edge_count();
  const auto edge = [&](std::size_t e) {
    element_values[e] = element::ss_shell_edge_element(
        static_cast<element::uint>(e), s, t, topology_.bending_stencils.data(), w.mu, w.eta, want,
        edge_rank_lower_.data(), edge_rank_full_.data(), outer_lower_.data(), outer_full_.data(),
        g1, g2, h11, h22, h12);
  };
  const auto face = [&](std::size_t f) {
    element_values[edge_count + f] = element::ss_shell_face_element(
        static_cast<element::uint>(f), s, t, topology_.faces.data(), w.lambda, want,
        face_rank_lower_.data(), face_rank_full_.data(), outer_lower_.data(), outer_full_.data(),
        g1, g2, h11, h22, h12);
  };
  if (parts == part_value) {
    // Nothing is scattered: no colouring needed.
    parallel_for(edge_count, edge);
    parallel_for(topology_.face_count(), face);
    return;
  }
  for (std::size_t c = 0; c + 1 < edge_colour_start_.size(); ++c) {
    const std::size_t begin = edge_colour_start_[c];
    parallel_for(edge_colour_start_[c + 1] - begin,
                 [&](std::size_t i) { edge(edge_order_[begin + i]); });
  }
  for (std::size_t c = 0; c + 1 < face_colour_start_.size(); ++c) {
    const std::size_t begin = face_colour_start_[c];
    parallel_for(face_colour_start_[c + 1] - begin,
                 [&](std::size_t i) { face(face_order_[begin + i]); });
  }
}

void DiscreteShellsEnergy::evaluate_opencl(const Eigen::VectorXd& s, const Eigen::VectorXd& t,
                                           unsigned parts, EnergyEvaluation& out,
                                           double* element_values) const {
  Device& d = *device_;
  const std::lock_guard<std::mutex> lock(d.mutex);
  const std::size_t n = dimension();
  const std::size_t edge_count = topology_.edge_count();
  const std::size_t face_count = topology_.face_count();
  const auto want = static_cast<cl_uint>(parts | part_value);
  opencl::guarded("evaluating the discrete-shells energy", [&] {
    ::cl::CommandQueue& queue = d.runtime.queue();
    queue.enqueueWriteBuffer(d.s, CL_FALSE, 0, n * sizeof(double), s.data());
    queue.enqueueWriteBuffer(d.t, CL_FALSE, 0, n * sizeof(double), t.data());
    const auto zero = [&](const ::cl::Buffer& buffer, std::size_t count) {
      queue.enqueueFillBuffer(buffer, 0.0, 0, count * sizeof(double));
    };
    if (parts & part_gradient_1) zero(d.gradient_1, n);
    if (parts & part_gradient_2) zero(d.gradient_2, n);
    if (parts & part_hessian_11) zero(d.hessian_11, outer_lower_.back());
    if (parts & part_hessian_22) zero(d.hessian_22, outer_lower_.back());
    if (parts & part_hessian_12) zero(d.hessian_12, outer_full_.back());
    const auto launch = [&](::cl::Kernel& kernel, std::size_t begin, std::size_t count) {
      kernel.setArg(4, static_cast<cl_uint>(begin));
      kernel.setArg(5, static_cast<cl_uint>(count));
      kernel.setArg(7, want);
      opencl::enqueue_items(queue, kernel, count);
    };
    if (parts == part_value) {
      launch(d.edge_kernel, 0, edge_count);
      launch(d.face_kernel, 0, face_count);
    } else {
      for (std::size_t c = 0; c + 1 < edge_colour_start_.size(); ++c)
        launch(d.edge_kernel, edge_colour_start_[c],
               edge_colour_start_[c + 1] - edge_colour_start_[c]);
      for (std::size_t c = 0; c + 1 < face_colour_start_.size(); ++c)
        launch(d.face_kernel, face_colour_start_[c],
               face_colour_start_[c + 1] - face_colour_start_[c]);
    }
    const auto read = [&](const ::cl::Buffer& buffer, std::size_t count, double* target) {
      queue.enqueueReadBuffer(buffer, CL_FALSE, 0, count * sizeof(double), target);
    };
    if (parts & part_gradient_1) read(d.gradient_1, n, out.gradient_1.data());
    if (parts & part_gradient_2) read(d.gradient_2, n, out.gradient_2.data());
    if (parts & part_hessian_11) read(d.hessian_11, outer_lower_.back(), out.hessian_11.valuePtr());
    if (parts & part_hessian_22) read(d.hessian_22, outer_lower_.back(), out.hessian_22.valuePtr());
    if (parts & part_hessian_12) read(d.hessian_12, outer_full_.back(), out.hessian_12.valuePtr());
    read(d.element_values, edge_count + face_count, element_values);
    queue.finish();
  });
}

}  // namespace shellspline::shells
