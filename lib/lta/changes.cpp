#include "lta/changes.h"

#include <algorithm>
#include <cmath>

#include "cl/element_shim.h"
#include "common/error.h"
#include "mesh/validate.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_geometry.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::lta {
namespace {

void accumulate(const std::vector<double>& a, const std::vector<double>& b, BlockChange& out) {
  if (a.empty() || b.empty() || a.size() != b.size()) return;
  double squared = 0.0, norm_b = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = a[i] - b[i];
    squared += d * d;
    norm_b += b[i] * b[i];
    out.max_abs = std::max(out.max_abs, std::abs(d));
  }
  out.max_l2 = std::max(out.max_l2, std::sqrt(squared));
  if (norm_b > 0.0) out.max_relative = std::max(out.max_relative, std::sqrt(squared / norm_b));
  ++out.frames;
}

/// Flipped faces of `b` against `a`, and degenerate faces of `b`.
void check_faces(const std::vector<std::uint32_t>& faces, const std::vector<double>& a,
                 const std::vector<double>& b, BlockChange& out) {
  std::size_t flipped = 0, degenerate = 0;
  for (std::size_t t = 0; t < faces.size() / 3; ++t) {
    const auto corner = [&](const std::vector<double>& p, std::size_t q) {
      return element::vload3(faces[3 * t + q], p.data());
    };
    const element::double3 b0 = corner(b, 0), b1 = corner(b, 1), b2 = corner(b, 2);
    const double longest =
        std::max({element::length(b1 - b0), element::length(b2 - b1), element::length(b0 - b2)});
    if (!(element::ss_triangle_area(b0, b1, b2) >
          mesh::degenerate_area_tolerance * longest * longest))
      ++degenerate;
    const element::double3 normal_a =
        element::cross(corner(a, 1) - corner(a, 0), corner(a, 2) - corner(a, 0));
    if (element::dot(element::cross(b1 - b0, b2 - b0), normal_a) < 0.0) ++flipped;
  }
  out.max_flipped_faces = std::max(out.max_flipped_faces, flipped);
  out.max_degenerate_faces = std::max(out.max_degenerate_faces, degenerate);
}

}  // namespace

std::vector<BlockChange> measure_changes(stack::Reader& a, stack::Reader& b,
                                         const ChangeOptions& options) {
  const stack::Header& ha = a.header();
  const stack::Header& hb = b.header();
  if (ha.vertex_count != hb.vertex_count || ha.faces != hb.faces)
    throw_bad_input(b.name(), "describes another mesh than " + a.name());
  std::vector<BlockChange> blocks(4);
  blocks[0].tag = stack::tag_positions;
  blocks[1].tag = stack::tag_lengths;
  blocks[2].tag = stack::tag_angles;
  blocks[3].tag = stack::tag_areas;
  stack::Frame fa, fb;
  bool have_a = a.next(fa), have_b = b.next(fb);
  std::size_t shared = 0;
  while (have_a && have_b) {
    const std::int64_t ta = ha.frames[a.frames_read() - 1].time + options.offset;
    const std::int64_t tb = hb.frames[b.frames_read() - 1].time;
    if (ta < tb) {
      have_a = a.next(fa);
    } else if (tb < ta) {
      have_b = b.next(fb);
    } else {
      accumulate(fa.positions, fb.positions, blocks[0]);
      if (!fa.positions.empty() && !fb.positions.empty())
        check_faces(ha.faces, fa.positions, fb.positions, blocks[0]);
      accumulate(fa.lengths, fb.lengths, blocks[1]);
      accumulate(fa.angles, fb.angles, blocks[2]);
      accumulate(fa.areas, fb.areas, blocks[3]);
      ++shared;
      have_a = a.next(fa);
      have_b = b.next(fb);
    }
  }
  while (have_a) have_a = a.next(fa);
  while (have_b) have_b = b.next(fb);
  if (shared == 0) throw_bad_input(b.name(), "shares no frame time with " + a.name());
  return blocks;
}

}  // namespace shellspline::lta
