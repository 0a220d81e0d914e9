// Device requests (cl/runtime.h): parsing `--device` and settling `auto` for a mesh.

#include <catch2/catch.hpp>

#include "cl/runtime.h"
#include "common/error.h"

using namespace shellspline;
using opencl::Backend;

TEST_CASE("device requests parse, and bad ones are usage errors", "[runtime]") {
  CHECK(opencl::parse_device_request("auto").backend == Backend::automatic);
  CHECK(opencl::parse_device_request("cpu").backend == Backend::cpu);
  const opencl::DeviceRequest second = opencl::parse_device_request("opencl:1");
  CHECK(second.backend == Backend::opencl);
  CHECK(second.index == std::optional<std::size_t>(1));
  try {
    opencl::parse_device_request("gpu");
    FAIL("accepted 'gpu'");
  } catch (const Error& error) {
    CHECK(error.code() == ExitCode::usage);
  }
}

TEST_CASE("auto takes the CPU path for small meshes; explicit requests stay", "[runtime]") {
  const std::size_t small = opencl::automatic_opencl_minimum_vertices - 1;
  const std::size_t large = opencl::automatic_opencl_minimum_vertices;
  CHECK(opencl::request_for_mesh({}, small).backend == Backend::cpu);
  CHECK(opencl::request_for_mesh({}, large).backend == Backend::automatic);
  const opencl::DeviceRequest device = opencl::parse_device_request("opencl:0");
  const opencl::DeviceRequest kept = opencl::request_for_mesh(device, small);
  CHECK(kept.backend == Backend::opencl);
  CHECK(kept.index == device.index);
  CHECK(opencl::request_for_mesh({Backend::cpu, {}}, large).backend == Backend::cpu);
}
