// spline_bench: the nonlinear spline's benchmarks (docs/benchmarks.md, issue 6) without the
// stack tools: builds the keyframes, the piecewise geodesic and the spline, and prints timings,
// F_K and the work counters.
//
//   build/bench/spline_bench ellipsoids [K] [options]   three ellipsoids (Fig. 3), eta 0.1
//   build/bench/spline_bench sphere [options]           unitSphere1, defX, defY at 0, 3, 6, eta
//   0.01 build/bench/spline_bench cactus [K] [options]       cactus5, 0, 13 at 0, K/2, K, eta 1e-3
// options: --optimizer newton|lbfgs|gradient-descent  --tol T  --max-iter N  --memory N
//          --no-precondition  --no-predict  --midpoint-tol T  --subdivision N  --eta E
//          --sigma S  --cpu  --verbose

#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "cl/runtime.h"
#include "mesh/mesh_io.h"
#include "mesh/synthetic.h"
#include "mesh/topology.h"
#include "shells/shell_energy.h"
#include "solve/library_threads.h"
#include "spline/piecewise_geodesic.h"
#include "spline/spline_solver.h"

using namespace shellspline;

namespace {

Eigen::VectorXd as_vector(const std::vector<double>& values) {
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IONBF, 0);
  solve::use_serial_blas_unless_asked();  // as the tools do
  if (argc < 2) {
    std::fprintf(stderr, "usage: spline_bench ellipsoids|sphere|cactus [K] [options]\n");
    return 2;
  }
  const std::string set = argv[1];
  int first_option = 2;
  int steps = set == "sphere" ? 6 : set == "cactus" ? 10 : 12;
  if (argc > 2 && argv[2][0] != '-') {
    steps = std::atoi(argv[2]);
    first_option = 3;
  }
  spline::SplineOptions options;
  int subdivision = 11;
  double eta = set == "ellipsoids" ? 0.1 : set == "sphere" ? 0.01 : 1e-3;
  bool cpu = false, verbose = false;
  for (int i = first_option; i < argc; ++i) {
    const std::string option = argv[i];
    const auto next = [&] { return std::string(i + 1 < argc ? argv[++i] : ""); };
    if (option == "--optimizer")
      options.optimizer = spline::parse_optimizer(next());
    else if (option == "--tol")
      options.gradient.tolerance = std::stod(next());
    else if (option == "--max-iter")
      options.gradient.max_iterations = std::stoi(next());
    else if (option == "--memory")
      options.gradient.memory = std::stoi(next());
    else if (option == "--forcing")
      options.gradient.forcing = std::stod(next());
    else if (option == "--block-jacobi")
      options.energy.couple_time = false;
    else if (option == "--no-precondition")
      options.precondition = false;
    else if (option == "--no-predict")
      options.energy.predict_midpoints = false;
    else if (option == "--midpoint-tol")
      options.energy.midpoint_tolerance = std::stod(next());
    else if (option == "--subdivision")
      subdivision = std::stoi(next());
    else if (option == "--eta")
      eta = std::stod(next());
    else if (option == "--sigma")
      options.energy.sigma = std::stod(next());
    else if (option == "--cpu")
      cpu = true;
    else if (option == "--verbose")
      verbose = true;
    else {
      std::fprintf(stderr, "spline_bench: unknown option %s\n", option.c_str());
      return 2;
    }
  }

  // Step 1: the keyframes.
  std::vector<double> positions;
  std::vector<std::uint32_t> faces, fixed;
  std::vector<Eigen::VectorXd> keys;
  // The shared data: $SHELLSPLINE_SHARED_DATA, else ../shared/data beside the repository.
  const char* environment = std::getenv("SHELLSPLINE_SHARED_DATA");
  const std::string source = __FILE__;
  const std::string data =
      environment ? environment : source.substr(0, source.rfind("/bench/")) + "/../shared/data";
  if (set == "ellipsoids") {
    const mesh::KeyframeSet keyframes = mesh::ellipsoid_keyframes(subdivision);
    faces = keyframes.faces;
    for (const auto& pose : keyframes.poses) keys.push_back(as_vector(pose));
  } else {
    const std::vector<std::string> names =
        set == "sphere"
            ? std::vector<std::string>{"sphere/unitSphere1.ply", "sphere/unitSphere1_defX.ply",
                                       "sphere/unitSphere1_defY.ply"}
            : std::vector<std::string>{"cactus/cactus5.ply", "cactus/cactus0.ply",
                                       "cactus/cactus13.ply"};
    for (const std::string& name : names) {
      const mesh::MeshData mesh_data = mesh::read_mesh(data + "/" + name);
      faces = mesh_data.faces;
      keys.push_back(as_vector(mesh_data.positions));
    }
    if (set == "cactus")
      fixed = mesh::read_index_list(data + "/cactus/cactusBottomMask_indices.txt",
                                    static_cast<std::size_t>(keys[0].size() / 3));
  }
  const std::size_t vertex_count = static_cast<std::size_t>(keys[0].size() / 3);
  const mesh::Topology topology = mesh::build_topology(vertex_count, faces, set);
  opencl::Runtime& runtime = opencl::Runtime::instance();
  const shells::DiscreteShellsEnergy energy(topology, {1.0, 1.0, eta}, runtime,
                                            !cpu && runtime.uses_opencl());
  const auto count = static_cast<std::size_t>(steps + 1);
  spline::SplineFrames frames;
  frames.count = count;
  frames.held.assign(count, 0);
  const std::size_t key_frames[3] = {0, count / 2, count - 1};
  std::vector<Eigen::VectorXd> shells(count);
  for (std::size_t k = 0; k < count; ++k)
    shells[k] = keys[k < count / 4 ? 0 : k < 3 * count / 4 ? 1 : 2];
  for (int j = 0; j < 3; ++j) {
    frames.held[key_frames[j]] = 1;
    shells[key_frames[j]] = keys[static_cast<std::size_t>(j)];
  }
  std::printf("%s: %zu vertices, K = %d, eta = %g, %zu fixed vertices, %s\n", set.c_str(),
              vertex_count, steps, eta, fixed.size(), energy.uses_opencl() ? "OpenCL" : "CPU");

  // Step 2: the piecewise geodesic, then the spline.
  auto start = std::chrono::steady_clock::now();
  solve::NewtonOptions geodesic_options;
  spline::piecewise_geodesic(energy, &topology, frames, shells, fixed, geodesic_options);
  const double geodesic_seconds = seconds_since(start);
  start = std::chrono::steady_clock::now();
  const spline::SplineReport report = spline::minimize_spline(
      energy, frames, shells, fixed, options, [&](int iteration, double value, double gradient) {
        if (verbose)
          std::printf("  iteration %d  F %.12g  |g| %.3e  (%.2f s)\n", iteration, value, gradient,
                      seconds_since(start));
      });
  const double spline_seconds = seconds_since(start);
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const solve::GradientReport& o = report.optimizer;
  std::printf(
      "optimizer %s: %s after %d iterations, %d evaluations; F_K %.10g (geodesic %.10g), "
      "|g| %.3e = %.2e of the initial\n",
      spline::to_string(options.optimizer).c_str(), o.stop_reason.c_str(), o.iterations,
      o.evaluations, report.spline_energy, report.initial_spline_energy, o.gradient_norm,
      o.gradient_norm / o.initial_gradient_norm);
  std::printf(
      "seconds: geodesic %.2f, spline %.2f: midpoints %.2f, adjoints %.2f (summed over threads), "
      "Hessians %.2f, %d products %.2f, preconditioner %.2f; midpoint Newton steps %d in %d "
      "solves (%d failed); peak RSS %.0f MiB\n",
      geodesic_seconds, spline_seconds, report.statistics.midpoint_seconds,
      report.statistics.adjoint_seconds, report.hessian_seconds, report.hessian_products,
      report.product_seconds, report.precondition_seconds, report.statistics.midpoint_iterations,
      report.statistics.midpoint_solves, report.statistics.midpoint_failures,
      static_cast<double>(usage.ru_maxrss) / 1024.0);
  return o.converged ? 0 : 4;
}
