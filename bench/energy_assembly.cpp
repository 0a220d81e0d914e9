// Times one evaluation of the discrete-shells energy with both gradients and all three Hessian
// blocks, W[a, b], and reports the peak resident memory.
//   build/bench/energy_assembly a.ply b.ply [repetitions] [cpu|opencl]

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "cl/runtime.h"
#include "mesh/mesh_io.h"
#include "mesh/topology.h"
#include "shells/shell_energy.h"

using namespace shellspline;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s a.ply b.ply [repetitions] [cpu|opencl]\n", argv[0]);
    return 2;
  }
  const int repetitions = argc > 3 ? std::atoi(argv[3]) : 5;
  const std::string backend = argc > 4 ? argv[4] : "cpu";
  opencl::Runtime::configure(opencl::parse_device_request(backend));
  const mesh::MeshData a = mesh::read_mesh(argv[1]);
  const mesh::MeshData b = mesh::read_mesh(argv[2]);
  const mesh::Topology topology = mesh::build_topology(a.positions.size() / 3, a.faces, argv[1]);
  const auto start = std::chrono::steady_clock::now();
  const shells::DiscreteShellsEnergy energy(topology, {}, opencl::Runtime::instance());
  const double setup =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Eigen::VectorXd s = Eigen::Map<const Eigen::VectorXd>(
      a.positions.data(), static_cast<Eigen::Index>(a.positions.size()));
  const Eigen::VectorXd t = Eigen::Map<const Eigen::VectorXd>(
      b.positions.data(), static_cast<Eigen::Index>(b.positions.size()));
  shells::EnergyEvaluation out;
  std::vector<double> seconds;
  for (int r = 0; r < repetitions; ++r) {
    const auto begin = std::chrono::steady_clock::now();
    energy.evaluate(s, t, shells::part_all, out);
    seconds.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());
  }
  std::sort(seconds.begin(), seconds.end());
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("vertices %zu edges %zu faces %zu backend %s\n", topology.vertex_count,
              topology.edge_count(), topology.face_count(),
              energy.uses_opencl() ? "opencl" : "cpu");
  std::printf(
      "setup (patterns, colouring) %.3f s; evaluation (value, gradients, 3 Hessian blocks): median "
      "%.3f s, "
      "min %.3f s over %d; W = %.6g; Hessian entries %ld lower + %ld full; peak RSS %.0f MiB\n",
      setup, seconds[seconds.size() / 2], seconds.front(), repetitions, out.value,
      static_cast<long>(out.hessian_11.nonZeros()), static_cast<long>(out.hessian_12.nonZeros()),
      static_cast<double>(usage.ru_maxrss) / 1024.0);
  return 0;
}
