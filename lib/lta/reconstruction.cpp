#include "lta/reconstruction.h"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <type_traits>

#include "cl/element_shim.h"
#include "common/clock.h"
#include "common/error.h"
#include "common/parallel.h"
#include "mesh/triangle_flips.h"
#include "solve/gauss_newton.h"
#include "solve/pcg.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "lta_residuals.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::lta {
namespace {

using Index = Eigen::Index;

Index as_index(std::size_t value) {
  return static_cast<Index>(value);
}

/// Orthonormal basis (#dofs by 6) of the infinitesimal rigid motions of the free vertices:
/// translations and rotations about the centroid.
Eigen::MatrixXd rigid_motion_basis(const ReconstructionPattern& pattern,
                                   const std::vector<double>& positions) {
  const std::size_t free_count = pattern.free_vertices.size();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const std::uint32_t v : pattern.free_vertices)
    centroid += Eigen::Vector3d(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
  centroid /= static_cast<double>(free_count);
  Eigen::MatrixXd basis = Eigen::MatrixXd::Zero(as_index(3 * free_count), 6);
  for (std::size_t a = 0; a < free_count; ++a) {
    const std::uint32_t v = pattern.free_vertices[a];
    const Eigen::Vector3d p =
        Eigen::Vector3d(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]) - centroid;
    const Index row = as_index(3 * a);
    for (int c = 0; c < 3; ++c) basis(row + c, c) = 1.0;
    // Columns 3..5: e_c x p.
    basis(row + 1, 3) = -p.z();
    basis(row + 2, 3) = p.y();
    basis(row + 0, 4) = p.z();
    basis(row + 2, 4) = -p.x();
    basis(row + 0, 5) = -p.y();
    basis(row + 1, 5) = p.x();
  }
  // Modified Gram-Schmidt, in a fixed order (deterministic).
  for (Index c = 0; c < 6; ++c) {
    for (Index previous = 0; previous < c; ++previous)
      basis.col(c) -= basis.col(previous).dot(basis.col(c)) * basis.col(previous);
    basis.col(c) /= basis.col(c).norm();
  }
  return basis;
}

void project_out(const Eigen::MatrixXd& basis, Eigen::VectorXd& v) {
  if (basis.cols() == 0) return;
  const Eigen::Matrix<double, 6, 1> coefficients = basis.transpose() * v;
  v.noalias() -= basis * coefficients;
}

/// The rotation nearest to `m` (polar decomposition), a proper rotation.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  if ((u * svd.matrixV().transpose()).determinant() < 0.0) u.col(2) = -u.col(2);
  return u * svd.matrixV().transpose();
}

/// The rotation maximising tr(R^T m), refined from `start` by the fixed-point iteration of
/// Mueller et al. 2016 ("A robust method to extract the rotational part of deformations"): a
/// few cheap steps when `start` is close, as between Gauss-Newton steps.
Eigen::Matrix3d refined_rotation(const Eigen::Matrix3d& m, const Eigen::Matrix3d& start) {
  Eigen::Quaterniond q(start);
  for (int iteration = 0; iteration < 8; ++iteration) {
    const Eigen::Matrix3d r = q.toRotationMatrix();
    const Eigen::Vector3d torque =
        r.col(0).cross(m.col(0)) + r.col(1).cross(m.col(1)) + r.col(2).cross(m.col(2));
    const double alignment =
        std::abs(r.col(0).dot(m.col(0)) + r.col(1).dot(m.col(1)) + r.col(2).dot(m.col(2)));
    const Eigen::Vector3d omega = torque / (alignment + 1e-300);
    const double angle = omega.norm();
    if (angle < 1e-6) break;  // a preconditioner needs no more
    q = (Eigen::Quaterniond(Eigen::AngleAxisd(angle, omega / angle)) * q).normalized();
  }
  return q.toRotationMatrix();
}

/// Moves `positions` rigidly onto `target` in the least-squares sense (equal centroids, and
/// the first moment condition sum (t_i - t) x (p_i - p) = 0).
void align_rigidly(std::vector<double>& positions, const std::vector<double>& target) {
  const std::size_t n = positions.size() / 3;
  Eigen::Vector3d p_centroid = Eigen::Vector3d::Zero(), t_centroid = Eigen::Vector3d::Zero();
  for (std::size_t v = 0; v < n; ++v) {
    p_centroid += Eigen::Vector3d(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
    t_centroid += Eigen::Vector3d(target[3 * v], target[3 * v + 1], target[3 * v + 2]);
  }
  p_centroid /= static_cast<double>(n);
  t_centroid /= static_cast<double>(n);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  for (std::size_t v = 0; v < n; ++v)
    covariance +=
        (Eigen::Vector3d(target[3 * v], target[3 * v + 1], target[3 * v + 2]) - t_centroid) *
        (Eigen::Vector3d(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]) - p_centroid)
            .transpose();
  const Eigen::Matrix3d rotation = nearest_rotation(covariance);
  for (std::size_t v = 0; v < n; ++v) {
    const Eigen::Vector3d p(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
    const Eigen::Vector3d moved = rotation * (p - p_centroid) + t_centroid;
    for (int c = 0; c < 3; ++c) positions[3 * v + static_cast<std::size_t>(c)] = moved[c];
  }
}

double bounding_box_diagonal(const std::vector<double>& positions) {
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d high = -low;
  for (std::size_t v = 0; v < positions.size() / 3; ++v)
    for (int c = 0; c < 3; ++c) {
      low[c] = std::min(low[c], positions[3 * v + static_cast<std::size_t>(c)]);
      high[c] = std::max(high[c], positions[3 * v + static_cast<std::size_t>(c)]);
    }
  return (high - low).norm();
}

}  // namespace

LinearSolver parse_linear_solver(const std::string& word) {
  if (word == "direct") return LinearSolver::direct;
  if (word == "pcg") return LinearSolver::pcg;
  if (word == "rotated-pcg") return LinearSolver::rotated_pcg;
  throw Error(ExitCode::usage, "--linear-solver",
              "'" + word + "' is not one of direct, pcg, rotated-pcg");
}

ReconstructionPattern::ReconstructionPattern(const mesh::Topology& mesh_topology,
                                             const std::vector<std::uint32_t>& fixed_vertices,
                                             bool analyse)
    : topology(mesh_topology), fixed(fixed_vertices) {
  const std::size_t edge_count = topology.edge_count();
  const std::size_t face_count = topology.face_count();

  // Step 1: the free vertices.
  free_index.assign(topology.vertex_count, 0);
  for (const std::uint32_t v : fixed) free_index[v] = -1;
  for (std::uint32_t v = 0; v < topology.vertex_count; ++v)
    if (free_index[v] >= 0) {
      free_index[v] = static_cast<std::int32_t>(free_vertices.size());
      free_vertices.push_back(v);
    }
  if (free_vertices.empty()) throw_bad_input("fixed vertices", "every vertex is fixed");

  // Step 2: each residual's free vertex entries, in the layout of kernels/lta_residuals.h.
  residual_count = 2 * edge_count + face_count;
  jacobian_size = 18 * edge_count + 9 * face_count;
  residual_begin.reserve(residual_count + 1);
  residual_begin.push_back(0);
  const auto add_entry = [&](std::uint32_t v, std::size_t offset) {
    if (free_index[v] < 0) return;
    entry_dof.push_back(3 * free_index[v]);
    entry_offset.push_back(offset);
  };
  const std::uint32_t* stencil = topology.bending_stencils.data();
  for (std::size_t e = 0; e < edge_count; ++e) {
    add_entry(stencil[4 * e], 6 * e);
    add_entry(stencil[4 * e + 1], 6 * e + 3);
    residual_begin.push_back(entry_dof.size());
  }
  for (std::size_t e = 0; e < edge_count; ++e) {
    if (stencil[4 * e + 3] != mesh::no_index)
      for (std::size_t q = 0; q < 4; ++q)
        add_entry(stencil[4 * e + q], 6 * edge_count + 12 * e + 3 * q);
    residual_begin.push_back(entry_dof.size());
  }
  for (std::size_t t = 0; t < face_count; ++t) {
    for (std::size_t q = 0; q < 3; ++q)
      add_entry(topology.faces[3 * t + q], 18 * edge_count + 9 * t + 3 * q);
    residual_begin.push_back(entry_dof.size());
  }

  // The same entries at every gradient of the layout, absent ones at the padding.
  gradient_dof.assign(jacobian_size / 3, static_cast<std::int32_t>(dof_count()));
  for (std::size_t p = 0; p < entry_dof.size(); ++p)
    gradient_dof[entry_offset[p] / 3] = entry_dof[p];

  // Step 3: the blocks of J^T J's lower triangle: every pair of entries of one residual,
  // bucketed by column block and sorted by row block within it.
  struct Contribution {
    std::uint32_t row, column;
    std::size_t offset_row, offset_column;
  };
  std::vector<std::vector<Contribution>> columns(free_vertices.size());
  for (std::size_t r = 0; r < residual_count; ++r)
    for (std::size_t p = residual_begin[r]; p < residual_begin[r + 1]; ++p)
      for (std::size_t q = residual_begin[r]; q < residual_begin[r + 1]; ++q) {
        const auto a = static_cast<std::uint32_t>(entry_dof[p] / 3);
        const auto b = static_cast<std::uint32_t>(entry_dof[q] / 3);
        if (a > b || (a == b && p == q))
          columns[b].push_back({a, b, entry_offset[p], entry_offset[q]});
      }
  for (std::vector<Contribution>& list : columns) {
    std::stable_sort(list.begin(), list.end(),
                     [](const Contribution& x, const Contribution& y) { return x.row < y.row; });
    for (std::size_t c = 0; c < list.size(); ++c) {
      if (c == 0 || list[c].row != list[c - 1].row) {
        block_begin.push_back(contribution_a.size());
        block_row.push_back(list[c].row);
        block_column.push_back(list[c].column);
      }
      contribution_a.push_back(list[c].offset_row);
      contribution_b.push_back(list[c].offset_column);
    }
    std::vector<Contribution>().swap(list);
  }
  block_begin.push_back(contribution_a.size());

  // Step 4: compressed columns of the lower triangle; a diagonal block keeps rows >= column.
  const std::size_t block_count = block_row.size();
  const std::size_t n = dof_count();
  std::vector<int> outer(n + 1, 0);
  for (std::size_t k = 0; k < block_count; ++k)
    for (std::uint32_t c = 0; c < 3; ++c)
      outer[3 * block_column[k] + c + 1] +=
          block_row[k] == block_column[k] ? static_cast<int>(3 - c) : 3;
  for (std::size_t c = 0; c < n; ++c) outer[c + 1] += outer[c];
  lower.resize(as_index(n), as_index(n));
  lower.resizeNonZeros(static_cast<Index>(outer[n]));
  std::copy(outer.begin(), outer.end(), lower.outerIndexPtr());
  block_position.resize(3 * block_count);
  std::vector<int> next(outer.begin(), outer.end() - 1);
  for (std::size_t k = 0; k < block_count; ++k)
    for (std::uint32_t c = 0; c < 3; ++c) {
      const std::size_t column = 3 * block_column[k] + c;
      const std::uint32_t first_row = block_row[k] == block_column[k] ? c : 0;
      block_position[3 * k + c] = static_cast<std::size_t>(next[column]);
      for (std::uint32_t r = first_row; r < 3; ++r) {
        lower.innerIndexPtr()[next[column]] = static_cast<int>(3 * block_row[k] + r);
        lower.valuePtr()[next[column]++] = 0.0;
      }
    }
  if (analyse) {
    solve::CholmodWorkspace workspace;
    analysis = std::make_unique<solve::CholeskyAnalysis>(lower, 3, workspace);
  }
}

bool ReconstructionPattern::factorizations_are_large() const {
  return analysis && analysis->factor_nonzeros() * static_cast<double>(sizeof(double)) > 256e6;
}

double ReconstructionPattern::factorization_cost_in_solves() const {
  return analysis ? analysis->factorization_flops() / (4.0 * analysis->factor_nonzeros()) : 1.0;
}

struct Preconditioner {
  std::unique_ptr<solve::CholeskyFactor> factor;          ///< double precision, or
  std::unique_ptr<solve::SinglePrecisionFactor> rounded;  ///< its single-precision copy
  std::vector<double> anchor;                             ///< #V*3: the shell J^T J was taken at
  Eigen::MatrixXd rigid_basis;  ///< its rigid motions (empty when vertices are fixed)
};

struct ShellReconstructor::State : solve::LeastSquaresProblem {
  struct Device {
    ::cl::CommandQueue queue;
    ::cl::Kernel kernel;
    ::cl::Buffer positions, stencils, faces, targets, sqrt_weights, residuals, jacobian;
  };

  const ReconstructionPattern& pattern;
  ReconstructionOptions options;
  bool moments_fix_rigid_motions;
  std::unique_ptr<Device> device;
  solve::CholmodWorkspace workspace;

  // The frame: targets and weights in residual layout, full positions, last evaluation.
  std::vector<double> targets, sqrt_weights, positions, residuals, jacobian;
  std::vector<double> linearized_positions;   ///< the shell of the last linearisation
  std::vector<double> displacement;           ///< #V*3: a step, fixed vertices at 0
  std::vector<double> padded_in, padded_out;  ///< vectors of the products, with 3 padding zeros
  double scale = 1.0;
  double target_energy = 0.0;  ///< sum of weight x target^2: the scale of the residuals
  Eigen::MatrixXd rigid_basis;
  std::vector<Eigen::Matrix3d> rotations;  ///< per free vertex: anchor -> current shell
  std::shared_ptr<const Preconditioner>* preconditioner = nullptr;
  bool preconditioner_is_fresh = false;  ///< made at the current linearisation
  /// Refactorize before the next solve at a shell the factorization was not made at: asked for
  /// at the start of a frame, or by a step whose CG with an older factorization ran long.
  bool refresh_requested = false;
  bool rotations_current = false;  ///< fitted in this frame: the next fit starts from them
  double anchor_misfit = 0.0;      ///< worst relative one-ring misfit of the rotated anchor
  /// This thread's double factor, refactorized in place: the direct solver's, or the one that
  /// single-precision preconditioners are rounded from (see factorize_here()).
  std::unique_ptr<solve::CholeskyFactor> thread_factor;
  Eigen::SparseMatrix<double> matrix;
  Eigen::VectorXd residual_space, work;
  std::vector<double> solve_scratch;
  FrameSolveReport* report = nullptr;
  std::function<void(const ReconstructionStep&)> trace;

  State(const ReconstructionPattern& p, const ReconstructionOptions& o, opencl::Runtime& runtime)
      : pattern(p), options(o), moments_fix_rigid_motions(p.fixed.empty()) {
    targets.resize(pattern.residual_count);
    sqrt_weights.resize(pattern.residual_count);
    residuals.resize(pattern.residual_count);
    jacobian.resize(pattern.jacobian_size);
    if (!options.use_opencl) return;
    if (!runtime.uses_opencl())
      throw Error(ExitCode::device, "OpenCL",
                  "reconstruction kernels requested but no device is in use");
    const mesh::Topology& topology = pattern.topology;
    opencl::guarded("setting up the reconstruction kernels", [&] {
      device = std::make_unique<Device>();
      device->queue = runtime.make_queue();
      device->kernel = runtime.kernel("lta_residuals", "lta_residuals");
      device->positions =
          opencl::allocate<double>(runtime, 3 * topology.vertex_count, CL_MEM_READ_ONLY);
      device->stencils = opencl::upload(runtime, topology.bending_stencils);
      device->faces = opencl::upload(runtime, topology.faces);
      device->targets = opencl::allocate<double>(runtime, pattern.residual_count, CL_MEM_READ_ONLY);
      device->sqrt_weights =
          opencl::allocate<double>(runtime, pattern.residual_count, CL_MEM_READ_ONLY);
      device->residuals =
          opencl::allocate<double>(runtime, pattern.residual_count, CL_MEM_WRITE_ONLY);
      device->jacobian =
          opencl::allocate<double>(runtime, pattern.jacobian_size, CL_MEM_WRITE_ONLY);
      ::cl::Kernel& k = device->kernel;
      k.setArg(0, device->positions);
      k.setArg(1, device->stencils);
      k.setArg(2, device->faces);
      k.setArg(3, device->targets);
      k.setArg(4, device->sqrt_weights);
      k.setArg(5, static_cast<cl_uint>(topology.edge_count()));
      k.setArg(6, static_cast<cl_uint>(topology.face_count()));
      k.setArg(8, device->residuals);
      k.setArg(9, device->jacobian);
    });
  }

  // --- The frame's data ---------------------------------------------------------------

  void set_targets(const FrameTargets& frame) {
    const std::size_t edge_count = pattern.topology.edge_count();
    const EnergyParameters& p = options.parameters;
    const ReferenceWeights& w = *frame.weights;
    for (std::size_t e = 0; e < edge_count; ++e) {
      const double length = (*frame.lengths)[e];
      targets[e] = length;
      sqrt_weights[e] = length > 0.0 ? std::sqrt(p.mu * w.lengths[e]) : 0.0;
      targets[edge_count + e] = (*frame.angles)[e];
      sqrt_weights[edge_count + e] = std::sqrt(p.eta * w.angles[e]);
    }
    for (std::size_t t = 0; t < pattern.topology.face_count(); ++t) {
      const double area = (*frame.areas)[t];
      targets[2 * edge_count + t] = area;
      sqrt_weights[2 * edge_count + t] = area > 0.0 ? std::sqrt(p.lambda * w.areas[t]) : 0.0;
    }
    target_energy = 0.0;
    for (std::size_t r = 0; r < targets.size(); ++r)
      target_energy += sqrt_weights[r] * sqrt_weights[r] * targets[r] * targets[r];
    if (device)
      opencl::guarded("uploading targets", [&] {
        device->queue.enqueueWriteBuffer(device->targets, CL_FALSE, 0,
                                         targets.size() * sizeof(double), targets.data());
        device->queue.enqueueWriteBuffer(device->sqrt_weights, CL_FALSE, 0,
                                         sqrt_weights.size() * sizeof(double), sqrt_weights.data());
      });
  }

  void set_dofs(const Eigen::VectorXd& x) {
    for (std::size_t a = 0; a < pattern.free_vertices.size(); ++a)
      for (std::size_t c = 0; c < 3; ++c)
        positions[3 * pattern.free_vertices[a] + c] = x[as_index(3 * a + c)];
  }

  Eigen::VectorXd dofs() const {
    Eigen::VectorXd x(as_index(pattern.dof_count()));
    for (std::size_t a = 0; a < pattern.free_vertices.size(); ++a)
      for (std::size_t c = 0; c < 3; ++c)
        x[as_index(3 * a + c)] = positions[3 * pattern.free_vertices[a] + c];
    return x;
  }

  void run_residuals(bool with_jacobian) {
    const mesh::Topology& topology = pattern.topology;
    const std::size_t items = topology.edge_count() + topology.face_count();
    const auto edge_count = static_cast<element::uint>(topology.edge_count());
    const auto face_count = static_cast<element::uint>(topology.face_count());
    if (!device) {
      parallel_for(items, [&](std::size_t item) {
        element::ss_lta_residual_item(static_cast<element::uint>(item), edge_count, face_count,
                                      positions.data(), topology.bending_stencils.data(),
                                      topology.faces.data(), targets.data(), sqrt_weights.data(),
                                      with_jacobian ? 1 : 0, residuals.data(), jacobian.data());
      });
      return;
    }
    opencl::guarded("evaluating residuals", [&] {
      ::cl::CommandQueue& queue = device->queue;
      queue.enqueueWriteBuffer(device->positions, CL_FALSE, 0, positions.size() * sizeof(double),
                               positions.data());
      device->kernel.setArg(7, static_cast<cl_uint>(with_jacobian ? 1 : 0));
      opencl::enqueue_items(queue, device->kernel, items);
      queue.enqueueReadBuffer(device->residuals, with_jacobian ? CL_FALSE : CL_TRUE, 0,
                              residuals.size() * sizeof(double), residuals.data());
      if (with_jacobian)
        queue.enqueueReadBuffer(device->jacobian, CL_TRUE, 0, jacobian.size() * sizeof(double),
                                jacobian.data());
    });
  }

  double residual_energy() const {
    double sum = 0.0;
    for (const double r : residuals) sum += r * r;
    return std::isfinite(sum) ? sum : std::numeric_limits<double>::infinity();
  }

  // --- Products with J, J^T and J^T J ---------------------------------------------------

  /// out = J v (residual space).
  void jacobian_times(const Eigen::VectorXd& v, Eigen::VectorXd& out) {
    out.resize(as_index(pattern.residual_count));
    multiply(&v, nullptr, out.data(), nullptr);
  }

  /// out = J^T t for t in residual space (given as a plain array).
  void jacobian_transpose_times(const double* t, Eigen::VectorXd& out) {
    multiply(nullptr, t, nullptr, &out);
  }

  /// out = J^T J v, the CG operator's product: per residual its entry of J v, then its terms
  /// of J^T at once, in one pass over the Jacobian.
  void normal_times(const Eigen::VectorXd& v, Eigen::VectorXd& out) {
    multiply(&v, nullptr, nullptr, &out);
  }

  /// The products with J over the layout's rows: lengths (2 gradients), angles (4), areas (3),
  /// against `v` padded with zeros for the absent vertices. Each row's entry of J v is v's
  /// terms summed in stencil order (or `weights[r]` without v); `rows_out` receives them, and
  /// `out` (J^T of them) sums each coordinate's terms in increasing residual order. So every
  /// product gives the same bits however it is combined.
  void multiply(const Eigen::VectorXd* v, const double* weights, double* rows_out,
                Eigen::VectorXd* out) {
    const std::size_t n = pattern.dof_count();
    if (v) {
      padded_in.resize(n + 3);
      std::copy_n(v->data(), n, padded_in.data());
      std::fill_n(padded_in.data() + n, 3, 0.0);
    }
    if (out) padded_out.assign(n + 3, 0.0);
    const double* in = padded_in.data();
    double* sums = padded_out.data();
    const double* gradients = jacobian.data();
    const std::int32_t* dofs = pattern.gradient_dof.data();
    std::size_t row = 0;
    const auto rows = [&](auto per_row, std::size_t count) {
      constexpr std::size_t width = decltype(per_row)::value;
      for (std::size_t k = 0; k < count; ++k, ++row) {
        const std::size_t first = width * k;
        double entry = 0.0;
        if (v) {
          for (std::size_t q = 0; q < width; ++q) {
            const double* g = gradients + 3 * (first + q);
            const double* x = in + dofs[first + q];
            entry += g[0] * x[0] + g[1] * x[1] + g[2] * x[2];
          }
        } else {
          entry = weights[row];
        }
        if (rows_out) rows_out[row] = entry;
        if (out)
          for (std::size_t q = 0; q < width; ++q) {
            const double* g = gradients + 3 * (first + q);
            double* y = sums + dofs[first + q];
            y[0] += entry * g[0];
            y[1] += entry * g[1];
            y[2] += entry * g[2];
          }
      }
      gradients += 3 * width * count;
      dofs += width * count;
    };
    const std::size_t edge_count = pattern.topology.edge_count();
    rows(std::integral_constant<std::size_t, 2>{}, edge_count);
    rows(std::integral_constant<std::size_t, 4>{}, edge_count);
    rows(std::integral_constant<std::size_t, 3>{}, pattern.topology.face_count());
    if (out) {
      out->resize(as_index(n));
      std::copy_n(sums, n, out->data());
    }
  }

  /// The lower triangle of J^T J, gathered block by block (no atomics, fixed order).
  void assemble(Eigen::SparseMatrix<double>& out) const {
    if (out.nonZeros() != pattern.lower.nonZeros()) out = pattern.lower;
    double* values = out.valuePtr();
    for (std::size_t k = 0; k + 1 < pattern.block_begin.size(); ++k) {
      double block[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
      for (std::size_t p = pattern.block_begin[k]; p < pattern.block_begin[k + 1]; ++p) {
        const double* ga = jacobian.data() + pattern.contribution_a[p];
        const double* gb = jacobian.data() + pattern.contribution_b[p];
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) block[r][c] += ga[r] * gb[c];
      }
      const bool diagonal = pattern.block_row[k] == pattern.block_column[k];
      for (std::uint32_t c = 0; c < 3; ++c) {
        std::size_t position = pattern.block_position[3 * k + c];
        for (std::uint32_t r = diagonal ? c : 0; r < 3; ++r) values[position++] = block[r][c];
      }
    }
  }

  // --- Rotations of the preconditioner ---------------------------------------------------

  /// Per free vertex, the rotation that best maps its one-ring in the anchor shell onto the
  /// current shell: from an SVD, or refined from the previous fit of this frame (`warm`).
  void fit_rotations(const std::vector<double>& anchor, bool warm) {
    const mesh::Topology& topology = pattern.topology;
    const std::vector<double>& x = linearized_positions;
    std::vector<Eigen::Matrix3d> covariance(topology.vertex_count, Eigen::Matrix3d::Zero());
    for (std::size_t e = 0; e < topology.edge_count(); ++e) {
      const std::uint32_t i = topology.edge_vertices[2 * e], j = topology.edge_vertices[2 * e + 1];
      const Eigen::Vector3d current(x[3 * j] - x[3 * i], x[3 * j + 1] - x[3 * i + 1],
                                    x[3 * j + 2] - x[3 * i + 2]);
      const Eigen::Vector3d before(anchor[3 * j] - anchor[3 * i],
                                   anchor[3 * j + 1] - anchor[3 * i + 1],
                                   anchor[3 * j + 2] - anchor[3 * i + 2]);
      const Eigen::Matrix3d outer = current * before.transpose();
      covariance[i] += outer;
      covariance[j] += outer;
    }
    rotations.resize(pattern.free_vertices.size());
    for (std::size_t a = 0; a < pattern.free_vertices.size(); ++a) {
      const Eigen::Matrix3d& m = covariance[pattern.free_vertices[a]];
      rotations[a] = warm ? refined_rotation(m, rotations[a]) : nearest_rotation(m);
    }
    // How far the current shell is from the locally rotated anchor: per vertex, the relative
    // misfit of its one-ring's edges; the worst vertex says whether the factorization is stale.
    std::vector<double> misfit(topology.vertex_count, 0.0), size(topology.vertex_count, 0.0);
    for (std::size_t e = 0; e < topology.edge_count(); ++e) {
      const std::uint32_t ends[2] = {topology.edge_vertices[2 * e],
                                     topology.edge_vertices[2 * e + 1]};
      const Eigen::Vector3d current(x[3 * ends[1]] - x[3 * ends[0]],
                                    x[3 * ends[1] + 1] - x[3 * ends[0] + 1],
                                    x[3 * ends[1] + 2] - x[3 * ends[0] + 2]);
      const Eigen::Vector3d before(anchor[3 * ends[1]] - anchor[3 * ends[0]],
                                   anchor[3 * ends[1] + 1] - anchor[3 * ends[0] + 1],
                                   anchor[3 * ends[1] + 2] - anchor[3 * ends[0] + 2]);
      for (const std::uint32_t v : ends) {
        if (pattern.free_index[v] < 0) continue;
        misfit[v] += (current - rotations[static_cast<std::size_t>(pattern.free_index[v])] * before)
                         .squaredNorm();
        size[v] += before.squaredNorm();
      }
    }
    anchor_misfit = 0.0;
    for (std::size_t v = 0; v < topology.vertex_count; ++v)
      if (size[v] > 0.0) anchor_misfit = std::max(anchor_misfit, std::sqrt(misfit[v] / size[v]));
  }

  void rotate(Eigen::VectorXd& v, bool transpose) const {
    for (std::size_t a = 0; a < rotations.size(); ++a) {
      const Eigen::Vector3d block = v.segment<3>(as_index(3 * a));
      if (transpose)
        v.segment<3>(as_index(3 * a)) = rotations[a].transpose() * block;
      else
        v.segment<3>(as_index(3 * a)) = rotations[a] * block;
    }
  }

  // --- LeastSquaresProblem --------------------------------------------------------------

  double energy(const Eigen::VectorXd& x) override {
    set_dofs(x);
    run_residuals(false);
    return residual_energy();
  }

  double linearize(const Eigen::VectorXd& x, Eigen::VectorXd& gradient) override {
    set_dofs(x);
    linearized_positions = positions;
    run_residuals(true);
    jacobian_transpose_times(residuals.data(), gradient);
    // The mean diagonal of J^T J sets the scale of the damping.
    double diagonal = 0.0;
    for (std::size_t p = 0; p < pattern.entry_offset.size(); ++p) {
      const double* g = jacobian.data() + pattern.entry_offset[p];
      diagonal += g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
    }
    scale = diagonal > 0.0 ? diagonal / static_cast<double>(pattern.dof_count()) : 1.0;
    if (moments_fix_rigid_motions) rigid_basis = rigid_motion_basis(pattern, positions);
    preconditioner_is_fresh = false;
    if (options.linear_solver == LinearSolver::rotated_pcg && preconditioner && *preconditioner) {
      fit_rotations((*preconditioner)->anchor, rotations_current);
      rotations_current = true;
    }
    return residual_energy();
  }

  double curvature_scale() const override { return scale; }

  double fraction_before_jump(const Eigen::VectorXd& step) override {
    displacement.assign(positions.size(), 0.0);
    for (std::size_t a = 0; a < pattern.free_vertices.size(); ++a)
      for (std::size_t c = 0; c < 3; ++c)
        displacement[3 * pattern.free_vertices[a] + c] = step[as_index(3 * a + c)];
    return mesh::fraction_before_flip(pattern.topology, linearized_positions, displacement);
  }

  /// Residuals of relative size 1e-14 (positions that good are as exact as doubles allow).
  double negligible_energy() const override { return 1e-28 * target_energy; }

  double solve_damped(double damping, const Eigen::VectorXd& rhs, Eigen::VectorXd& step) override {
    if (options.linear_solver == LinearSolver::direct) {
      assemble(matrix);
      if (!thread_factor)
        thread_factor = std::make_unique<solve::CholeskyFactor>(*pattern.analysis, workspace);
      ++report->factorizations;
      if (!thread_factor->factorize(matrix, damping, workspace)) {
        step.setZero(rhs.size());
        return 0.0;
      }
      thread_factor->solve(rhs, step, workspace);
      project_out(rigid_basis, step);
    } else {
      const bool stale = options.linear_solver == LinearSolver::rotated_pcg &&
                         !preconditioner_is_fresh && anchor_misfit > options.stale_misfit;
      if (!*preconditioner || stale || (refresh_requested && !preconditioner_is_fresh))
        refactorize(damping);
      refresh_requested = false;
      const bool fresh_before = preconditioner_is_fresh;
      solve::PcgResult result = run_pcg(damping, rhs, step);
      const double refresh_after = 2.0 / 3.0 * options.factorization_in_solves;
      if (!fresh_before && options.factorization_in_solves > 0.0 &&
          cg_budget() > options.factorization_in_solves && result.iterations >= refresh_after)
        refresh_requested = true;
      if (!result.converged && !preconditioner_is_fresh) {
        refactorize(damping);
        result = run_pcg(damping, rhs, step);
      }
    }
    jacobian_times(step, residual_space);
    return residual_space.squaredNorm();
  }

  void refactorize(double shift) {
    // Release the old factor first (unless the keyframe's other side still holds it).
    preconditioner->reset();
    *preconditioner = factorize_here(shift);
    preconditioner_is_fresh = true;
    if (options.linear_solver == LinearSolver::rotated_pcg) {
      rotations.assign(pattern.free_vertices.size(), Eigen::Matrix3d::Identity());
      rotations_current = true;
      anchor_misfit = 0.0;
    }
  }

  std::shared_ptr<const Preconditioner> factorize_here(double shift) {
    auto made = std::make_shared<Preconditioner>();
    assemble(matrix);
    // A single-precision preconditioner is rounded from a double factor that this thread keeps
    // for the next factorization (no 19 MB allocated and cleared per cactus factorization),
    // unless such factors are large: then the rounding reuses the transient factor's memory,
    // and a thread holds no double factor between factorizations.
    const bool large_factor = pattern.factorizations_are_large();
    const bool keep_double = options.single_precision_preconditioner && !large_factor;
    std::unique_ptr<solve::CholeskyFactor>& factor = keep_double ? thread_factor : made->factor;
    if (!factor) factor = std::make_unique<solve::CholeskyFactor>(*pattern.analysis, workspace);
    ++report->factorizations;
    // J^T J + shift I is positive definite for shift > 0; grow the shift if rounding says no.
    for (double s = shift; !factor->factorize(matrix, s, workspace);
         s = std::max(10.0 * s, 1e-12 * scale))
      if (s > 1e6 * scale)
        throw Error(ExitCode::other, "reconstruction", "J^T J could not be factorized");
    if (options.single_precision_preconditioner) {
      made->rounded = keep_double
                          ? std::make_unique<solve::SinglePrecisionFactor>(*factor)
                          : std::make_unique<solve::SinglePrecisionFactor>(std::move(made->factor));
    }
    made->anchor = linearized_positions;
    made->rigid_basis = rigid_basis;
    return made;
  }

  /// CG iterations of one step's solve before it refactorizes.
  int cg_budget() const {
    return std::max(1,
                    static_cast<int>(options.cg_budget * pattern.factorization_cost_in_solves()));
  }

  solve::PcgResult run_pcg(double damping, const Eigen::VectorXd& rhs, Eigen::VectorXd& step) {
    const Preconditioner& p = **preconditioner;
    const bool rotated = options.linear_solver == LinearSolver::rotated_pcg;
    const solve::LinearOperator apply_matrix = [&](const Eigen::VectorXd& v, Eigen::VectorXd& y) {
      normal_times(v, y);
      y.noalias() += damping * v;
      project_out(rigid_basis, y);
    };
    const solve::LinearOperator apply_preconditioner = [&](const Eigen::VectorXd& r,
                                                           Eigen::VectorXd& z) {
      work = r;
      project_out(rigid_basis, work);
      if (rotated) rotate(work, true);
      project_out(p.rigid_basis, work);
      if (p.rounded)
        p.rounded->solve(work, z, solve_scratch);
      else
        p.factor->solve(work, z, workspace);
      project_out(p.rigid_basis, z);
      if (rotated) rotate(z, false);
      project_out(rigid_basis, z);
    };
    solve::PcgOptions pcg_options;
    pcg_options.relative_tolerance = options.cg_tolerance;
    pcg_options.max_iterations = cg_budget();
    pcg_options.stop = solve::PcgStop::preconditioned_residual;
    const solve::PcgResult result =
        solve::preconditioned_cg(apply_matrix, apply_preconditioner, rhs, step, pcg_options);
    report->cg_iterations += result.iterations;
    return result;
  }
};

ShellReconstructor::ShellReconstructor(const ReconstructionPattern& pattern,
                                       const ReconstructionOptions& options,
                                       opencl::Runtime& runtime)
    : state_(std::make_unique<State>(pattern, options, runtime)) {
  if (!pattern.analysis)
    throw Error(ExitCode::other, "reconstruction", "the pattern was not analysed");
}

ShellReconstructor::~ShellReconstructor() = default;

std::shared_ptr<const Preconditioner> ShellReconstructor::make_preconditioner(
    const FrameTargets& targets, const std::vector<double>& anchor) {
  State& state = *state_;
  FrameSolveReport report;
  state.report = &report;
  state.positions = anchor;
  state.set_targets(targets);
  Eigen::VectorXd gradient;
  state.linearize(state.dofs(), gradient);
  return state.factorize_here(solve::GaussNewtonOptions().initial_damping * state.scale);
}

FrameSolveReport ShellReconstructor::solve(const FrameTargets& targets,
                                           std::vector<double>& positions,
                                           std::shared_ptr<const Preconditioner>& preconditioner,
                                           bool refresh_preconditioner) {
  const auto start = std::chrono::steady_clock::now();
  State& state = *state_;
  FrameSolveReport report;
  state.report = &report;
  state.preconditioner = &preconditioner;
  state.refresh_requested = refresh_preconditioner;
  state.rotations_current = false;
  state.positions = positions;
  state.set_targets(targets);

  // Step 1: damped Gauss-Newton over the free coordinates.
  solve::GaussNewtonOptions gn;
  gn.step_tolerance = state.options.tolerance;
  gn.length_scale = bounding_box_diagonal(positions);
  gn.max_iterations = state.options.max_iterations;
  if (state.trace) {
    gn.on_step = [&, cg_before = 0, factorizations_before = 0,
                  last = start](const solve::GaussNewtonStep& step) mutable {
      const auto now = std::chrono::steady_clock::now();
      ReconstructionStep told;
      told.step = step;
      told.cg_iterations = report.cg_iterations - cg_before;
      told.factorizations = report.factorizations - factorizations_before;
      told.seconds = std::chrono::duration<double>(now - last).count();
      state.trace(told);
      cg_before = report.cg_iterations;
      factorizations_before = report.factorizations;
      last = now;
    };
  }
  Eigen::VectorXd x = state.dofs();
  const solve::GaussNewtonReport result = solve::solve_gauss_newton(state, x, gn);
  state.set_dofs(x);

  // Step 2: without fixed vertices, put the result where the initial guess was (a guess that
  // no step changed stays as it is, bit for bit).
  if (state.moments_fix_rigid_motions && result.accepted > 0)
    align_rigidly(state.positions, positions);
  positions = state.positions;
  report.iterations = result.iterations;
  report.initial_energy = result.initial_energy;
  report.final_energy = result.final_energy;
  report.converged = result.converged;
  report.seconds = seconds_since(start);
  state.preconditioner = nullptr;
  return report;
}

void ShellReconstructor::trace_steps(std::function<void(const ReconstructionStep&)> trace) {
  state_->trace = std::move(trace);
}

double ShellReconstructor::energy(const FrameTargets& targets,
                                  const std::vector<double>& positions) {
  State& state = *state_;
  state.positions = positions;
  state.set_targets(targets);
  state.run_residuals(false);
  return state.residual_energy();
}

void ShellReconstructor::evaluate(const FrameTargets& targets, const std::vector<double>& positions,
                                  std::vector<double>& residuals, std::vector<double>* jacobian) {
  State& state = *state_;
  state.positions = positions;
  state.set_targets(targets);
  state.run_residuals(jacobian != nullptr);
  residuals = state.residuals;
  if (jacobian) *jacobian = state.jacobian;
}

}  // namespace shellspline::lta

namespace shellspline::lta {

Eigen::SparseMatrix<double> ShellReconstructor::normal_matrix(
    const FrameTargets& targets, const std::vector<double>& positions) {
  State& state = *state_;
  state.positions = positions;
  state.set_targets(targets);
  state.run_residuals(true);
  Eigen::SparseMatrix<double> lower;
  state.assemble(lower);
  return lower;
}

void ShellReconstructor::normal_product(const Eigen::VectorXd& v, Eigen::VectorXd& y) {
  state_->normal_times(v, y);
}

}  // namespace shellspline::lta
