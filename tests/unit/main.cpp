// The unit tests' main: the OpenCL paths are tested wherever an OpenCL device with double
// precision exists, a CPU device (PoCL) included, which `auto` would pass over. An explicit
// SHELLSPLINE_DEVICE is honoured.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>

#include "cl/runtime.h"

int main(int argc, char** argv) {
  using namespace shellspline::opencl;
  const char* requested = std::getenv(device_environment_variable);
  const std::vector<DeviceInfo> devices = list_devices();
  const bool usable = std::any_of(devices.begin(), devices.end(),
                                  [](const DeviceInfo& device) { return device.double_precision; });
  if ((!requested || !*requested) && usable) Runtime::configure({Backend::opencl, std::nullopt});
  return Catch::Session().run(argc, argv);
}
