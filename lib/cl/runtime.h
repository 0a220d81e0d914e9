#pragma once
/// \file
/// The OpenCL runtime, wrapped once: device choice, programs built once per process from the
/// embedded kernels, and the CPU fallback that runs the same element formulas with OpenMP.

#include <CL/opencl.hpp>

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace shellspline::opencl {

/// Where per-element work runs.
enum class Backend {
  /// OpenCL on a double-precision device that is not a CPU, else the CPU path; the CPU path
  /// without looking for devices for meshes under automatic_opencl_minimum_vertices
  /// (Runtime::configure_for_mesh)
  automatic,
  cpu,     ///< the C++ CPU path (OpenMP), no OpenCL
  opencl,  ///< OpenCL (a CPU device if no other), failing (exit 5) when none is suitable
};

/// A parsed `--device` value: "auto", "cpu", "opencl" or "opencl:N" (N from --list-devices).
struct DeviceRequest {
  Backend backend = Backend::automatic;
  std::optional<std::size_t> index;
};

/// Environment variable that sets the default device request.
inline constexpr const char* device_environment_variable = "SHELLSPLINE_DEVICE";

/// \throw Error (exit 2) for anything else.
DeviceRequest parse_device_request(const std::string& text);

/// From SHELLSPLINE_DEVICE, else automatic. \throw Error (exit 2) for a bad value.
DeviceRequest device_request_from_environment();

/// One OpenCL device, as --list-devices shows it.
struct DeviceInfo {
  std::size_t index = 0;
  std::string platform;
  std::string name;
  std::string version;
  bool double_precision = false;
  /// A CPU device (CL_DEVICE_TYPE_CPU, e.g. PoCL): `auto` passes it over, since the CPU path
  /// runs the same formulas on the same cores without the context set-up and buffer copies.
  bool cpu = false;
};

/// Every OpenCL device of every platform, in the order "opencl:N" counts them.
std::vector<DeviceInfo> list_devices();

/// `auto` takes the CPU path for meshes with fewer vertices, without loading the OpenCL
/// platforms: that costs 0.04 s per process with PoCL (eight of the ten stages of the cactus
/// (20, .05) pipeline paid it), while one evaluation of such a mesh's element terms takes about
/// a millisecond on the CPU path (the descriptors of 10k vertices: 0.5 ms), no more than the
/// buffer transfers and launches of a device round trip.
inline constexpr std::size_t automatic_opencl_minimum_vertices = 10000;

/// `request` for a job on a mesh of `vertex_count` vertices: an automatic request becomes the
/// CPU path below automatic_opencl_minimum_vertices; every other request is kept.
DeviceRequest request_for_mesh(const DeviceRequest& request, std::size_t vertex_count);

/// The process-wide compute backend.
class Runtime {
 public:
  /// Chooses the device; call before the first instance() (tools do it from --device).
  static void configure(const DeviceRequest& request);
  /// Replaces the request by request_for_mesh(request, vertex_count). Tools call it once they
  /// know their mesh, before the first instance().
  static void configure_for_mesh(std::size_t vertex_count);
  /// The runtime, configured from the environment when configure() was not called.
  /// \throw Error (exit 5) when OpenCL was required and no suitable device exists.
  static Runtime& instance();

  /// True when element kernels run through OpenCL, false on the CPU path.
  bool uses_opencl() const { return static_cast<bool>(device_); }
  /// For messages: "OpenCL <device> (<platform>)" or "CPU (<n> threads)".
  std::string description() const;

  const ::cl::Context& context() const { return context_; }
  const ::cl::Device& device() const { return *device_; }
  /// The shared in-order queue. Threads that enqueue concurrently should make their own.
  ::cl::CommandQueue& queue() { return queue_; }
  ::cl::CommandQueue make_queue() const;

  /// A new kernel object for `name` in embedded program `program`; the program is built on
  /// first use and kept. \throw Error (exit 5) with the build log when the build fails.
  ::cl::Kernel kernel(const std::string& program, const std::string& name);

 private:
  explicit Runtime(const DeviceRequest& request);
  struct Programs;

  std::optional<::cl::Device> device_;
  ::cl::Context context_;
  ::cl::CommandQueue queue_;
  std::shared_ptr<Programs> programs_;
};

/// A device buffer holding a copy of `values` (read-only for kernels).
template <typename T>
::cl::Buffer upload(Runtime& runtime, const std::vector<T>& values) {
  return ::cl::Buffer(runtime.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                      values.size() * sizeof(T), const_cast<T*>(values.data()));
}

/// A device buffer of `count` elements of T.
template <typename T>
::cl::Buffer allocate(Runtime& runtime, std::size_t count, cl_mem_flags flags = CL_MEM_READ_WRITE) {
  return ::cl::Buffer(runtime.context(), flags, count * sizeof(T));
}

/// Enqueues `kernel` on `queue` over `count` work items in work groups of 64 (fewer
/// where the kernel allows fewer), the global size padded to whole groups: every kernel returns
/// for ids >= count. The group size is explicit because PoCL, left to choose, takes groups of
/// thousands of items, and its work-group functions of the energy kernels then crash.
void enqueue_items(::cl::CommandQueue& queue, ::cl::Kernel& kernel, std::size_t count);

/// Runs `action` and turns OpenCL errors into Error (exit 5) naming `what`.
template <typename Action>
auto guarded(const std::string& what, Action&& action) -> decltype(action());

[[noreturn]] void throw_device_error(const std::string& what, const ::cl::Error& error);

template <typename Action>
auto guarded(const std::string& what, Action&& action) -> decltype(action()) {
  try {
    return action();
  } catch (const ::cl::Error& error) {
    throw_device_error(what, error);
  }
}

}  // namespace shellspline::opencl
