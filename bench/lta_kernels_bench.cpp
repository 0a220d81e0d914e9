// Costs of the pieces of one LΘA reconstruction step on a real mesh: symbolic analysis,
// numeric factorization (BLAS on 1 and on all threads), one solve with the factor, one
// Gauss-Newton linearisation, one matrix-free J^T J product.
//   build/bench/lta_kernels_bench spline.lta [frame]

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>

#include "cl/runtime.h"
#include "common/idle_cores.h"
#include "lta/reconstruction.h"
#include "lta/reference.h"
#include "solve/library_threads.h"
#include "stack/frame_stack.h"

using namespace shellspline;

namespace {

/// The fastest of `repeats` runs: robust against other load on a shared machine.
double seconds(const std::function<void()>& work, int repeats) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    work();
    best = std::min(
        best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s spline.lta [frame]\n", argv[0]);
    return 2;
  }
  stack::Reader reader(argv[1]);
  const std::vector<stack::Frame> frames = stack::read_all_frames(reader);
  const std::size_t key = 0;
  const std::size_t target_frame = argc > 2 ? std::stoul(argv[2]) : frames.size() / 2;
  const mesh::Topology& topology = reader.topology();
  lta::ReferenceWeights weights;
  lta::reference_weights(topology, frames[key].lengths, frames[key].areas, "key", weights);
  lta::FrameTargets targets{&frames[target_frame].lengths, &frames[target_frame].angles,
                            &frames[target_frame].areas, &weights};

  const auto t0 = std::chrono::steady_clock::now();
  const lta::ReconstructionPattern pattern(topology, reader.header().fixed, false);
  const double pattern_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  solve::CholmodWorkspace workspace;
  std::unique_ptr<solve::CholeskyAnalysis> analysis;
  const double analysis_seconds = seconds(
      [&] { analysis = std::make_unique<solve::CholeskyAnalysis>(pattern.lower, 3, workspace); },
      1);
  std::unique_ptr<solve::CholeskyAnalysis> plain;
  const double plain_seconds = seconds(
      [&] { plain = std::make_unique<solve::CholeskyAnalysis>(pattern.lower, 1, workspace); }, 1);
  std::printf("mesh: %zu vertices, %zu unknowns, %ld nonzeros in the lower triangle of J^T J\n",
              topology.vertex_count, pattern.dof_count(),
              static_cast<long>(pattern.lower.nonZeros()));
  std::printf(
      "pattern: %.3f s; analysis, vertex-block ordering: %.3f s (L: %.3g nonzeros, %.3g flop); "
      "analysis, plain ordering: %.3f s (L: %.3g nonzeros, %.3g flop)\n",
      pattern_seconds, analysis_seconds, analysis->factor_nonzeros(),
      analysis->factorization_flops(), plain_seconds, plain->factor_nonzeros(),
      plain->factorization_flops());

  // A J^T J to factorize: the reconstructor's preconditioner at the keyframe does it, so time
  // the factorization through a copy of the assembled matrix instead.
  lta::ReconstructionOptions options;
  options.use_opencl = false;
  const lta::ReconstructionPattern analysed(topology, reader.header().fixed, true);
  lta::ShellReconstructor reconstructor(analysed, options, opencl::Runtime::instance());
  std::vector<double> residuals, jacobian;
  const double residual_seconds = seconds(
      [&] { reconstructor.evaluate(targets, frames[key].positions, residuals, &jacobian); }, 5);
  const double energy_seconds = seconds(
      [&] { reconstructor.evaluate(targets, frames[key].positions, residuals, nullptr); }, 5);
  std::printf("residuals + Jacobian blocks (CPU, %d threads): %.2f ms; residuals only: %.2f ms\n",
              omp_get_max_threads(), 1000 * residual_seconds, 1000 * energy_seconds);
  for (const bool serial : {true, false}) {
    std::unique_ptr<solve::ScopedSingleThreadedLibraries> guard;
    if (serial) guard = std::make_unique<solve::ScopedSingleThreadedLibraries>();
    std::shared_ptr<const lta::Preconditioner> p;
    const double factor_seconds =
        seconds([&] { p = reconstructor.make_preconditioner(targets, frames[key].positions); }, 3);
    std::printf("preconditioner (assemble + factorize), %s: %.1f ms\n",
                serial ? "BLAS and OpenMP serial" : "libraries threaded as they like",
                1000 * factor_seconds);
  }
  {
    const solve::ScopedSingleThreadedLibraries serial;
    const Eigen::SparseMatrix<double> lower =
        reconstructor.normal_matrix(targets, frames[key].positions);
    solve::CholeskyFactor factor(*analysed.analysis, workspace);
    const double diagonal = lower.diagonal().mean();
    const double numeric_seconds =
        seconds([&] { factor.factorize(lower, 1e-8 * diagonal, workspace); }, 3);
    Eigen::VectorXd b = Eigen::VectorXd::Ones(lower.rows()), x, y;
    const double solve_seconds = seconds([&] { factor.solve(b, x, workspace); }, 20);
    const solve::SinglePrecisionFactor rounded(factor);
    std::vector<double> scratch;
    const double rounded_seconds = seconds([&] { rounded.solve(b, y, scratch); }, 20);
    Eigen::VectorXd y2;
    const double lent_seconds = [&] {
      const ScopedIdleCores lent(1);
      return seconds([&] { rounded.solve(b, y2, scratch); }, 20);
    }();
    std::printf(
        "single-precision copy: %.1f MB, solve %.2f ms (%.2f ms with an idle core lent; the "
        "same result: %s), relative difference %.2g\n",
        static_cast<double>(rounded.bytes()) / 1e6, 1000 * rounded_seconds, 1000 * lent_seconds,
        y == y2 ? "yes" : "no", (x - y).norm() / x.norm());
    const double product_seconds = seconds([&] { reconstructor.normal_product(b, y); }, 20);
    std::printf(
        "serial: numeric factorization %.1f ms (factor %.1f MB), solve %.2f ms, matrix-free J^T J "
        "product %.2f ms\n",
        1000 * numeric_seconds, static_cast<double>(factor.bytes()) / 1e6, 1000 * solve_seconds,
        1000 * product_seconds);
  }
  return 0;
}
