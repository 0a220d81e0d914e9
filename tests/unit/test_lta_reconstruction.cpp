// LΘA reconstruction (eq. 12): Jacobian blocks against finite differences, CPU and OpenCL
// paths agreeing, and encode-then-reconstruct returning random meshes built in code from
// perturbed starts (up to a rigid motion when nothing is fixed) with every linear solver.

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <random>

#include "cl/runtime.h"
#include "fixtures.h"
#include "lta/reconstruction.h"
#include "lta/reference.h"
#include "shells/descriptors.h"

using namespace shellspline;

namespace {

struct Encoded {
  shells::Descriptors descriptors;
  lta::ReferenceWeights weights;
  lta::FrameTargets targets() const {
    lta::FrameTargets t;
    t.lengths = &descriptors.lengths;
    t.angles = &descriptors.angles;
    t.areas = &descriptors.areas;
    t.weights = &weights;
    return t;
  }
};

Encoded encode(const mesh::Topology& topology, const std::vector<double>& positions) {
  Encoded out;
  shells::DescriptorEvaluator evaluator(topology, opencl::Runtime::instance(), false);
  evaluator.evaluate(positions, out.descriptors);
  lta::reference_weights(topology, out.descriptors.lengths, out.descriptors.areas, "test",
                         out.weights);
  return out;
}

/// Largest vertex distance after the best rigid alignment of `a` onto `b`, over b's size.
double relative_shape_error(const std::vector<double>& a, const std::vector<double>& b) {
  const auto n = static_cast<Eigen::Index>(a.size() / 3);
  const Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> pa(a.data(), 3, n),
      pb(b.data(), 3, n);
  const Eigen::Vector3d ca = pa.rowwise().mean(), cb = pb.rowwise().mean();
  const Eigen::Matrix3d h = (pb.colwise() - cb) * (pa.colwise() - ca).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  if ((u * svd.matrixV().transpose()).determinant() < 0) u.col(2) = -u.col(2);
  const Eigen::Matrix3d r = u * svd.matrixV().transpose();
  const Eigen::Matrix<double, 3, Eigen::Dynamic> aligned = (r * (pa.colwise() - ca)).colwise() + cb;
  const double size = (pb.rowwise().maxCoeff() - pb.rowwise().minCoeff()).norm();
  return (aligned - pb).colwise().norm().maxCoeff() / size;
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

}  // namespace

TEST_CASE("reconstruction Jacobian blocks match finite differences of the residuals",
          "[lta][reconstruct]") {
  const test::TestMesh mesh = test::bumpy_grid(4, 3);
  const mesh::Topology topology = mesh.topology();
  std::mt19937 rng(11);
  // Targets of another shell, so that no residual is zero; one length and one area without target.
  Encoded encoded = encode(topology, test::perturbed(mesh.positions, 0.05, rng));
  encoded.descriptors.lengths[3] = -1.0;
  encoded.descriptors.areas[2] = 0.0;
  encoded.descriptors.angles[5] += 4.0 * M_PI;  // unwrapped targets are compared modulo 2 pi
  const lta::ReconstructionPattern pattern(topology, {}, true);
  lta::ReconstructionOptions options;
  options.parameters.eta = 0.3;
  lta::ShellReconstructor reconstructor(pattern, options, opencl::Runtime::instance());
  std::vector<double> residuals, jacobian, plus, minus;
  reconstructor.evaluate(encoded.targets(), mesh.positions, residuals, &jacobian);
  CHECK(residuals[3] == 0.0);
  CHECK(residuals[2 * topology.edge_count() + 2] == 0.0);

  // Column (v, c) of J by central differences, compared with the stored gradient blocks.
  const double h = 1e-6;
  for (std::size_t v = 0; v < topology.vertex_count; ++v)
    for (std::size_t c = 0; c < 3; ++c) {
      std::vector<double> x = mesh.positions;
      x[3 * v + c] += h;
      reconstructor.evaluate(encoded.targets(), x, plus, nullptr);
      x[3 * v + c] -= 2 * h;
      reconstructor.evaluate(encoded.targets(), x, minus, nullptr);
      for (std::size_t r = 0; r < pattern.residual_count; ++r) {
        double analytic = 0.0;
        for (std::size_t p = pattern.residual_begin[r]; p < pattern.residual_begin[r + 1]; ++p)
          if (static_cast<std::size_t>(pattern.entry_dof[p]) == 3 * v)
            analytic = jacobian[pattern.entry_offset[p] + c];
        const double numeric = (plus[r] - minus[r]) / (2 * h);
        INFO("residual " << r << ", vertex " << v << ", coordinate " << c);
        CHECK(analytic == Approx(numeric).margin(1e-7));
      }
    }
}

TEST_CASE("reconstruction residual kernels: OpenCL agrees with the CPU path",
          "[lta][reconstruct][opencl]") {
  if (!opencl::Runtime::instance().uses_opencl()) {
    WARN("no OpenCL device: kernel path not tested");
    return;
  }
  const test::TestMesh mesh = test::sphere(4);
  const mesh::Topology topology = mesh.topology();
  std::mt19937 rng(5);
  const Encoded encoded = encode(topology, test::perturbed(mesh.positions, 0.05, rng));
  const lta::ReconstructionPattern pattern(topology, {}, true);
  lta::ReconstructionOptions options;
  lta::ShellReconstructor cpu(pattern, options, opencl::Runtime::instance());
  options.use_opencl = true;
  lta::ShellReconstructor gpu(pattern, options, opencl::Runtime::instance());
  std::vector<double> r_cpu, j_cpu, r_gpu, j_gpu;
  cpu.evaluate(encoded.targets(), mesh.positions, r_cpu, &j_cpu);
  gpu.evaluate(encoded.targets(), mesh.positions, r_gpu, &j_gpu);
  CHECK(max_difference(r_cpu, r_gpu) < 1e-12);
  CHECK(max_difference(j_cpu, j_gpu) < 1e-12);
}

TEST_CASE("encode then reconstruct returns the mesh from a perturbed start", "[lta][reconstruct]") {
  std::mt19937 rng(2024);
  const lta::LinearSolver solvers[] = {lta::LinearSolver::direct, lta::LinearSolver::pcg,
                                       lta::LinearSolver::rotated_pcg};
  for (const test::TestMesh& mesh : {test::sphere(5), test::bumpy_grid(7, 6)}) {
    const mesh::Topology topology = mesh.topology();
    const std::vector<double> shell =
        test::random_rigid_motion(test::perturbed(mesh.positions, 0.02, rng), rng);
    const Encoded encoded = encode(topology, shell);
    for (const bool fix_some : {false, true}) {
      const std::vector<std::uint32_t> fixed =
          fix_some ? std::vector<std::uint32_t>{0, 1, 2, 7} : std::vector<std::uint32_t>{};
      const lta::ReconstructionPattern pattern(topology, fixed, true);
      for (const lta::LinearSolver solver : solvers) {
        lta::ReconstructionOptions options;
        options.tolerance = 1e-11;
        options.linear_solver = solver;
        lta::ShellReconstructor reconstructor(pattern, options, opencl::Runtime::instance());
        std::vector<double> start = test::perturbed(shell, 0.01, rng);
        for (const std::uint32_t v : fixed)
          for (std::size_t c = 0; c < 3; ++c) start[3 * v + c] = shell[3 * v + c];
        std::vector<double> result = start;
        std::shared_ptr<const lta::Preconditioner> preconditioner;
        const lta::FrameSolveReport report =
            reconstructor.solve(encoded.targets(), result, preconditioner);
        INFO("vertices " << topology.vertex_count << ", fixed " << fixed.size() << ", solver "
                         << static_cast<int>(solver) << ", iterations " << report.iterations);
        CHECK(report.converged);
        CHECK(report.final_energy < 1e-14 * report.initial_energy);
        if (fix_some)
          CHECK(max_difference(result, shell) < 1e-8);
        else
          CHECK(relative_shape_error(result, shell) < 1e-8);
      }
    }
  }
}

TEST_CASE("damped Gauss-Newton converges from a poor start", "[lta][reconstruct]") {
  // A bumpy grid from its flat projection, a sphere from a heavily jittered one.
  std::mt19937 rng(99);
  const test::TestMesh grid = test::bumpy_grid(8, 8);
  std::vector<double> flat = grid.positions;
  for (std::size_t v = 0; v < flat.size() / 3; ++v) flat[3 * v + 2] = 0.0;
  const test::TestMesh sphere = test::sphere(4);
  const std::pair<const test::TestMesh*, std::vector<double>> cases[] = {
      {&grid, test::perturbed(flat, 1e-3, rng)},
      {&sphere, test::perturbed(sphere.positions, 0.15, rng)}};
  for (const auto& [mesh, start] : cases) {
    const mesh::Topology topology = mesh->topology();
    const Encoded encoded = encode(topology, mesh->positions);
    const lta::ReconstructionPattern pattern(topology, {}, true);
    lta::ReconstructionOptions options;
    options.tolerance = 1e-11;
    options.max_iterations = 200;
    lta::ShellReconstructor reconstructor(pattern, options, opencl::Runtime::instance());
    std::vector<double> result = start;
    std::shared_ptr<const lta::Preconditioner> preconditioner;
    const lta::FrameSolveReport report =
        reconstructor.solve(encoded.targets(), result, preconditioner);
    INFO("vertices " << topology.vertex_count << ", iterations " << report.iterations << ", energy "
                     << report.initial_energy << " -> " << report.final_energy);
    CHECK(report.converged);
    CHECK(relative_shape_error(result, mesh->positions) < 1e-8);
  }
}
