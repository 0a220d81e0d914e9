#include "cl/runtime.h"

#include <omp.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <mutex>

#include "cl/embedded_kernels.h"
#include "common/error.h"

namespace shellspline::opencl {
namespace {

std::optional<DeviceRequest> configured_request;
std::once_flag runtime_once;
std::unique_ptr<Runtime> runtime_instance;

struct FoundDevice {
  ::cl::Device device;
  DeviceInfo info;
};

std::vector<FoundDevice> find_devices() {
  std::vector<FoundDevice> found;
  std::vector<::cl::Platform> platforms;
  try {
    ::cl::Platform::get(&platforms);
  } catch (const ::cl::Error&) {
    return found;  // no ICD or no platform: the CPU path remains
  }
  for (const ::cl::Platform& platform : platforms) {
    std::vector<::cl::Device> devices;
    try {
      platform.getDevices(CL_DEVICE_TYPE_ALL, &devices);
    } catch (const ::cl::Error&) {
      continue;
    }
    for (const ::cl::Device& device : devices) {
      DeviceInfo info;
      info.index = found.size();
      info.platform = platform.getInfo<CL_PLATFORM_NAME>();
      info.name = device.getInfo<CL_DEVICE_NAME>();
      info.version = device.getInfo<CL_DEVICE_VERSION>();
      info.double_precision = device.getInfo<CL_DEVICE_DOUBLE_FP_CONFIG>() != 0;
      info.cpu = (device.getInfo<CL_DEVICE_TYPE>() & CL_DEVICE_TYPE_CPU) != 0;
      found.push_back({device, info});
    }
  }
  return found;
}

std::string error_name(cl_int code) {
  switch (code) {
    case CL_BUILD_PROGRAM_FAILURE:
      return "CL_BUILD_PROGRAM_FAILURE";
    case CL_OUT_OF_RESOURCES:
      return "CL_OUT_OF_RESOURCES";
    case CL_OUT_OF_HOST_MEMORY:
      return "CL_OUT_OF_HOST_MEMORY";
    case CL_MEM_OBJECT_ALLOCATION_FAILURE:
      return "CL_MEM_OBJECT_ALLOCATION_FAILURE";
    case CL_INVALID_KERNEL_NAME:
      return "CL_INVALID_KERNEL_NAME";
    case CL_INVALID_WORK_GROUP_SIZE:
      return "CL_INVALID_WORK_GROUP_SIZE";
    case CL_INVALID_BUFFER_SIZE:
      return "CL_INVALID_BUFFER_SIZE";
    case CL_INVALID_ARG_SIZE:
      return "CL_INVALID_ARG_SIZE";
    default:
      return "OpenCL error " + std::to_string(code);
  }
}

}  // namespace

struct Runtime::Programs {
  std::mutex mutex;
  std::map<std::string, ::cl::Program> built;
};

DeviceRequest parse_device_request(const std::string& text) {
  if (text == "auto") return {Backend::automatic, std::nullopt};
  if (text == "cpu") return {Backend::cpu, std::nullopt};
  if (text == "opencl") return {Backend::opencl, std::nullopt};
  const std::string prefix = "opencl:";
  if (text.compare(0, prefix.size(), prefix) == 0 && text.size() > prefix.size() &&
      text.find_first_not_of("0123456789", prefix.size()) == std::string::npos && text.size() < 16)
    return {Backend::opencl, static_cast<std::size_t>(std::stoul(text.substr(prefix.size())))};
  throw Error(ExitCode::usage, "--device",
              "'" + text + "' is not one of auto, cpu, opencl, opencl:N");
}

DeviceRequest device_request_from_environment() {
  const char* value = std::getenv(device_environment_variable);
  if (!value || !*value) return {};
  try {
    return parse_device_request(value);
  } catch (const Error& error) {
    throw Error(ExitCode::usage, device_environment_variable, error.problem());
  }
}

std::vector<DeviceInfo> list_devices() {
  std::vector<DeviceInfo> infos;
  for (const FoundDevice& found : find_devices()) infos.push_back(found.info);
  return infos;
}

void Runtime::configure(const DeviceRequest& request) {
  configured_request = request;
}

DeviceRequest request_for_mesh(const DeviceRequest& request, std::size_t vertex_count) {
  DeviceRequest settled = request;
  if (request.backend == Backend::automatic && vertex_count < automatic_opencl_minimum_vertices)
    settled.backend = Backend::cpu;
  return settled;
}

void Runtime::configure_for_mesh(std::size_t vertex_count) {
  configured_request = request_for_mesh(
      configured_request ? *configured_request : device_request_from_environment(), vertex_count);
}

Runtime& Runtime::instance() {
  std::call_once(runtime_once, [] {
    const DeviceRequest request =
        configured_request ? *configured_request : device_request_from_environment();
    runtime_instance.reset(new Runtime(request));
  });
  return *runtime_instance;
}

Runtime::Runtime(const DeviceRequest& request) : programs_(std::make_shared<Programs>()) {
  if (request.backend == Backend::cpu) return;
  const std::vector<FoundDevice> devices = find_devices();
  const FoundDevice* chosen = nullptr;
  if (request.index) {
    if (*request.index >= devices.size())
      throw Error(ExitCode::device, "--device",
                  "there is no OpenCL device " + std::to_string(*request.index) + " (found " +
                      std::to_string(devices.size()) + "; see --list-devices)");
    chosen = &devices[*request.index];
    if (!chosen->info.double_precision)
      throw Error(ExitCode::device, "--device",
                  "OpenCL device '" + chosen->info.name + "' lacks double precision");
  } else {
    // The first device with double precision that is not a CPU device; `opencl` settles for a
    // CPU device when there is no other, `auto` then takes the CPU path.
    const auto first_usable = [&](bool cpu_too) -> const FoundDevice* {
      for (const FoundDevice& device : devices)
        if (device.info.double_precision && (cpu_too || !device.info.cpu)) return &device;
      return nullptr;
    };
    chosen = first_usable(false);
    if (!chosen && request.backend == Backend::opencl) chosen = first_usable(true);
  }
  if (!chosen) {
    if (request.backend == Backend::opencl)
      throw Error(ExitCode::device, "OpenCL",
                  devices.empty() ? "no OpenCL device found"
                                  : "no OpenCL device with double precision found");
    return;
  }
  guarded("creating the OpenCL context", [&] {
    device_ = chosen->device;
    context_ = ::cl::Context(*device_);
    queue_ = ::cl::CommandQueue(context_, *device_);
  });
}

std::string Runtime::description() const {
  if (!device_) return "CPU (" + std::to_string(omp_get_max_threads()) + " threads)";
  std::string platform;
  guarded("describing the device", [&] {
    platform = ::cl::Platform(device_->getInfo<CL_DEVICE_PLATFORM>()).getInfo<CL_PLATFORM_NAME>();
  });
  return "OpenCL " + device_->getInfo<CL_DEVICE_NAME>() + " (" + platform + ")";
}

::cl::CommandQueue Runtime::make_queue() const {
  return guarded("creating a command queue",
                 [&] { return ::cl::CommandQueue(context_, *device_); });
}

::cl::Kernel Runtime::kernel(const std::string& program_name, const std::string& name) {
  if (!device_) throw Error(ExitCode::device, "OpenCL", "kernel requested on the CPU path");
  ::cl::Program program;
  {
    const std::lock_guard<std::mutex> lock(programs_->mutex);
    auto found = programs_->built.find(program_name);
    if (found == programs_->built.end()) {
      const char* source = nullptr;
      for (const EmbeddedProgram& embedded : embedded_programs())
        if (program_name == embedded.name) source = embedded.source;
      if (!source)
        throw Error(ExitCode::device, "OpenCL", "no embedded program '" + program_name + "'");
      ::cl::Program built(context_, std::string(source));
      try {
        built.build(std::vector<::cl::Device>{*device_}, "-cl-std=CL1.2");
      } catch (const ::cl::Error& error) {
        std::string log;
        try {
          log = built.getBuildInfo<CL_PROGRAM_BUILD_LOG>(*device_);
        } catch (const ::cl::Error&) {
          log = "(no build log)";
        }
        throw Error(ExitCode::device, "OpenCL program " + program_name,
                    "build failed (" + error_name(error.err()) + "):\n" + log);
      }
      found = programs_->built.emplace(program_name, built).first;
    }
    program = found->second;
  }
  return guarded("creating kernel " + name, [&] { return ::cl::Kernel(program, name.c_str()); });
}

void enqueue_items(::cl::CommandQueue& queue, ::cl::Kernel& kernel, std::size_t count) {
  const std::size_t allowed =
      kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(queue.getInfo<CL_QUEUE_DEVICE>());
  const std::size_t group = std::max<std::size_t>(1, std::min<std::size_t>(64, allowed));
  const std::size_t global = std::max<std::size_t>(1, (count + group - 1) / group) * group;
  queue.enqueueNDRangeKernel(kernel, ::cl::NullRange, ::cl::NDRange(global), ::cl::NDRange(group));
}

void throw_device_error(const std::string& what, const ::cl::Error& error) {
  throw Error(
      ExitCode::device, "OpenCL",
      what + " failed: " + std::string(error.what()) + " (" + error_name(error.err()) + ")");
}

}  // namespace shellspline::opencl
