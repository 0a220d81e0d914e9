// Per-frame cost of the LΘA descriptors (lengths, dihedral angles, areas) on the CPU path and
// on the OpenCL device, without any I/O: the compute part of lta-encode.
//   build/bench/descriptor_throughput STACK [REPEATS]
// Prints milliseconds per frame (median over the frames and repeats) for each path.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "cl/runtime.h"
#include "common/parallel.h"
#include "shells/descriptors.h"
#include "stack/frame_stack.h"

using namespace shellspline;

namespace {

double median_ms(std::vector<double> samples) {
  std::sort(samples.begin(), samples.end());
  return samples[samples.size() / 2];
}

double time_path(const mesh::Topology& topology, const std::vector<std::vector<double>>& poses,
                 bool use_opencl, int repeats) {
  shells::DescriptorEvaluator evaluator(topology, opencl::Runtime::instance(), use_opencl);
  shells::Descriptors out;
  evaluator.evaluate(poses.front(), out);  // warm-up (kernel build, first touch)
  std::vector<double> samples;
  for (int r = 0; r < repeats; ++r)
    for (const std::vector<double>& pose : poses) {
      const auto begin = std::chrono::steady_clock::now();
      evaluator.evaluate(pose, out);
      const auto end = std::chrono::steady_clock::now();
      samples.push_back(std::chrono::duration<double, std::milli>(end - begin).count());
    }
  return median_ms(samples);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s STACK [REPEATS]\n", argv[0]);
    return 2;
  }
  const int repeats = argc > 2 ? std::stoi(argv[2]) : 3;
  stack::Reader reader(argv[1]);
  std::vector<std::vector<double>> poses;
  stack::Frame frame;
  while (reader.next(frame) && poses.size() < 8) poses.push_back(frame.positions);
  const mesh::Topology& topology = reader.topology();
  std::printf("%zu vertices, %zu edges, %zu faces, %zu poses x %d\n", topology.vertex_count,
              topology.edge_count(), topology.face_count(), poses.size(), repeats);
  const std::size_t threads = parallel_thread_count();
  std::printf("CPU, %zu threads:  %.2f ms per frame\n", threads,
              time_path(topology, poses, false, repeats));
  run_parallel_for_serially();
  std::printf("CPU, 1 thread:    %.2f ms per frame\n", time_path(topology, poses, false, repeats));
  if (opencl::Runtime::instance().uses_opencl())
    std::printf("OpenCL (%s): %.2f ms per frame\n",
                opencl::Runtime::instance().description().c_str(),
                time_path(topology, poses, true, repeats));
  return 0;
}
