#include "stack/point_cache.h"

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "common/error.h"
#include "stack/frame_stack.h"

namespace shellspline::stack {
namespace {

constexpr std::int64_t max_int32 = std::numeric_limits<std::int32_t>::max();

std::uint32_t float_bits(float value) {
  std::uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

/// Appends the 4 bytes of `bits` in little- or big-endian order.
void put_u32(std::vector<unsigned char>& out, std::uint32_t bits, bool big_endian) {
  for (int b = 0; b < 4; ++b) {
    const int shift = big_endian ? 8 * (3 - b) : 8 * b;
    out.push_back(static_cast<unsigned char>((bits >> shift) & 0xffU));
  }
}

void put_i32(std::vector<unsigned char>& out, std::int64_t value, bool big_endian) {
  put_u32(out, static_cast<std::uint32_t>(static_cast<std::int32_t>(value)), big_endian);
}

/// A float32 that stands for `value`. \throw Error (exit 3) beyond the float range.
float to_float(double value, const std::string& where) {
  if (!(std::abs(value) <= static_cast<double>(FLT_MAX)))
    throw_bad_input(where, "value " + std::to_string(value) + " does not fit a float32");
  return static_cast<float>(value);
}

}  // namespace

PointCacheFormat parse_point_cache_format(const std::string& name) {
  if (name == "pc2") return PointCacheFormat::pc2;
  if (name == "mdd") return PointCacheFormat::mdd;
  throw Error(ExitCode::usage, "--format", "'" + name + "' is not pc2 or mdd");
}

void export_point_cache(const std::string& stack_path, const PointCacheOptions& options,
                        OutputStream& output) {
  if (!(options.fps > 0) || !std::isfinite(options.fps))
    throw Error(ExitCode::usage, "--fps", "must be a positive number");
  Reader reader(stack_path);
  reader.require_kind(Kind::positions);
  const Header& header = reader.header();
  const std::string& name = reader.name();
  const bool big_endian = options.format == PointCacheFormat::mdd;
  if (header.vertex_count > static_cast<std::uint64_t>(max_int32) ||
      header.frame_count() > static_cast<std::uint64_t>(max_int32))
    throw_bad_input(name, "too many vertices or frames for a point cache (int32 counts)");
  const auto points = static_cast<std::int64_t>(header.vertex_count);
  const auto frames = static_cast<std::int64_t>(header.frame_count());

  // Step 1: the header, from the stack's header alone.
  std::vector<unsigned char> bytes;
  if (options.format == PointCacheFormat::pc2) {
    constexpr std::int64_t float_exact = std::int64_t{1} << 23;  // steps stay below 2^24
    for (const FrameTime& frame : header.frames)
      if (frame.time < -float_exact || frame.time > float_exact)
        throw_bad_input(name, "frame time " + std::to_string(frame.time) +
                                  " does not fit the float32 fields of PC2");
    const std::int64_t start = frames > 0 ? header.frames[0].time : 0;
    const std::int64_t step = frames > 1 ? header.frames[1].time - start : 1;
    for (std::int64_t i = 0; i < frames; ++i)
      if (header.frames[static_cast<std::size_t>(i)].time != start + i * step)
        throw_bad_input(name, "frame " + std::to_string(i) + ": time " +
                                  std::to_string(header.frames[static_cast<std::size_t>(i)].time) +
                                  " breaks the equal spacing PC2 needs (use --format mdd)");
    const char signature[12] = {'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', '\0'};
    bytes.insert(bytes.end(), signature, signature + 12);
    put_i32(bytes, 1, false);
    put_i32(bytes, points, false);
    put_u32(bytes, float_bits(static_cast<float>(start)), false);
    put_u32(bytes, float_bits(static_cast<float>(step)), false);
    put_i32(bytes, frames, false);
  } else {
    put_i32(bytes, frames, true);
    put_i32(bytes, points, true);
    for (const FrameTime& frame : header.frames)
      put_u32(bytes,
              float_bits(
                  to_float(static_cast<double>(frame.time) / options.fps, name + ": frame times")),
              true);
  }
  output.write(bytes.data(), bytes.size());

  // Step 2: the frames, one at a time.
  Frame frame;
  while (reader.next(frame)) {
    const std::string where = name + ": frame " + std::to_string(reader.frames_read() - 1);
    bytes.clear();
    bytes.reserve(4 * frame.positions.size());
    for (const double value : frame.positions)
      put_u32(bytes, float_bits(to_float(value, where)), big_endian);
    output.write(bytes.data(), bytes.size());
  }
}

}  // namespace shellspline::stack
