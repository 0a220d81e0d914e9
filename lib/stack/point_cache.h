#pragma once
/// \file
/// `fstack export`: a positions stack as a point cache that animation packages read
/// (layouts in docs/point-caches.md).

#include <string>

#include "common/byte_stream.h"

namespace shellspline::stack {

/// The point-cache formats.
enum class PointCacheFormat {
  pc2,  ///< 3ds Max / Blender PC2: little-endian, uniformly spaced samples
  mdd,  ///< LightWave / Blender / Maya MDD: big-endian, a time in seconds per frame
};

/// Options of export_point_cache().
struct PointCacheOptions {
  PointCacheFormat format = PointCacheFormat::pc2;
  double fps = 24;  ///< MDD frame times are frame time / fps seconds; unused by PC2
};

/// Parses "pc2" or "mdd". \throw Error (exit 2) for anything else.
PointCacheFormat parse_point_cache_format(const std::string& name);

/// Streams every frame of the positions stack at `stack_path` to `output` as a point cache,
/// coordinates rounded to float32. PC2 needs equally spaced frame times (its start frame is
/// the first time, its sample rate the spacing).
/// \throw Error (exit 3) for a stack of another kind, unequally spaced times in PC2, counts or
///        coordinates a float32 or int32 field cannot hold; (exit 2) for a bad fps.
void export_point_cache(const std::string& stack_path, const PointCacheOptions& options,
                        OutputStream& output);

}  // namespace shellspline::stack
