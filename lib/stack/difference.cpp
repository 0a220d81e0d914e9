#include "stack/difference.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace shellspline::stack {
namespace {

void accumulate(const std::vector<double>& a, const std::vector<double>& b, BlockDifference& out) {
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

}  // namespace

std::vector<BlockDifference> compare_stacks(Reader& a, Reader& b) {
  const Header& ha = a.header();
  const Header& hb = b.header();
  if (ha.vertex_count != hb.vertex_count || ha.faces != hb.faces)
    throw_bad_input(b.name(), "describes another mesh than " + a.name());
  std::vector<BlockDifference> blocks(4);
  blocks[0].tag = tag_positions;
  blocks[1].tag = tag_lengths;
  blocks[2].tag = tag_angles;
  blocks[3].tag = tag_areas;
  Frame fa, fb;
  bool have_a = a.next(fa), have_b = b.next(fb);
  std::size_t shared = 0;
  while (have_a && have_b) {
    const std::int64_t ta = ha.frames[a.frames_read() - 1].time;
    const std::int64_t tb = hb.frames[b.frames_read() - 1].time;
    if (ta < tb) {
      have_a = a.next(fa);
    } else if (tb < ta) {
      have_b = b.next(fb);
    } else {
      accumulate(fa.positions, fb.positions, blocks[0]);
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

}  // namespace shellspline::stack
