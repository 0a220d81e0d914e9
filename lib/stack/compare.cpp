#include "stack/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/error.h"
#include "mesh/rigid_alignment.h"
#include "mesh/topology.h"
#include "stack/frame_stack.h"

namespace shellspline::stack {
namespace {

void require_same_mesh(const Reader& a, const Reader& b) {
  const Header& ha = a.header();
  const Header& hb = b.header();
  if (ha.kind != hb.kind)
    throw_bad_input(b.name(), "kind '" + to_string(hb.kind) + "' differs from " + a.name() +
                                  "'s '" + to_string(ha.kind) + "'");
  if (ha.vertex_count != hb.vertex_count)
    throw_bad_input(b.name(), "has " + std::to_string(hb.vertex_count) + " vertices but " +
                                  a.name() + " has " + std::to_string(ha.vertex_count));
  mesh::require_same_faces(hb.faces, b.name(), ha.faces, a.name());
}

/// Max and RMS of the Euclidean distances between corresponding points.
BlockDifference point_difference(const std::vector<double>& a, const std::vector<double>& b) {
  BlockDifference difference{"POSI", 0, 0};
  double sum = 0;
  for (std::size_t v = 0; v < a.size(); v += 3) {
    const double squared = (a[v] - b[v]) * (a[v] - b[v]) +
                           (a[v + 1] - b[v + 1]) * (a[v + 1] - b[v + 1]) +
                           (a[v + 2] - b[v + 2]) * (a[v + 2] - b[v + 2]);
    sum += squared;
    difference.max = std::max(difference.max, squared);
  }
  difference.max = std::sqrt(difference.max);
  difference.rms = std::sqrt(sum / static_cast<double>(a.size() / 3));
  return difference;
}

/// Max and RMS of the absolute differences between corresponding values.
BlockDifference value_difference(const char* block, const std::vector<double>& a,
                                 const std::vector<double>& b) {
  BlockDifference difference{block, 0, 0};
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = std::abs(a[i] - b[i]);
    sum += d * d;
    difference.max = std::max(difference.max, d);
  }
  difference.rms = std::sqrt(sum / static_cast<double>(a.size()));
  return difference;
}

std::string difference_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  return text;
}

}  // namespace

Comparison compare_stacks(const std::string& path_a, const std::string& path_b,
                          const CompareOptions& options) {
  // Step 1: both headers; the stacks must share kind and connectivity.
  Reader a(path_a);
  Reader b(path_b);
  require_same_mesh(a, b);
  Comparison comparison;
  comparison.frame_count_a = a.header().frame_count();
  comparison.frame_count_b = b.header().frame_count();
  comparison.within_tolerance = comparison.frame_count_a == comparison.frame_count_b;

  // Step 2: the frames in lockstep; the longer stack is still read to its end (and verified).
  const bool positions = a.header().kind == Kind::positions;
  Frame frame_a, frame_b;
  bool more_a = a.next(frame_a);
  bool more_b = b.next(frame_b);
  while (more_a && more_b) {
    FrameDifference frame;
    frame.index = comparison.frames.size();
    frame.time_a = a.header().frames[frame.index].time;
    frame.time_b = b.header().frames[frame.index].time;
    if (positions) {
      if (options.rigid)
        mesh::apply_rigid_motion(mesh::best_rigid_motion(frame_b.positions, frame_a.positions),
                                 frame_b.positions);
      frame.blocks.push_back(point_difference(frame_a.positions, frame_b.positions));
    } else {
      frame.blocks.push_back(value_difference("LENG", frame_a.lengths, frame_b.lengths));
      frame.blocks.push_back(value_difference("ANGL", frame_a.angles, frame_b.angles));
      frame.blocks.push_back(value_difference("AREA", frame_a.areas, frame_b.areas));
    }
    if (frame.time_a != frame.time_b) comparison.within_tolerance = false;
    for (const BlockDifference& block : frame.blocks)
      if (!(block.max <= options.tolerance)) comparison.within_tolerance = false;
    comparison.frames.push_back(std::move(frame));
    more_a = a.next(frame_a);
    more_b = b.next(frame_b);
  }
  while (more_a) more_a = a.next(frame_a);
  while (more_b) more_b = b.next(frame_b);
  return comparison;
}

std::string format_comparison(const Comparison& comparison, const CompareOptions& options) {
  std::string out = "# frame time-a time-b";
  const std::vector<BlockDifference> no_blocks;
  const std::vector<BlockDifference>& first =
      comparison.frames.empty() ? no_blocks : comparison.frames.front().blocks;
  for (const BlockDifference& block : first) out += " max-" + block.block + " rms-" + block.block;
  out += "\n";
  double worst = 0;
  std::size_t worst_frame = 0;
  for (const FrameDifference& frame : comparison.frames) {
    out += std::to_string(frame.index) + " " + std::to_string(frame.time_a) + " " +
           std::to_string(frame.time_b);
    for (const BlockDifference& block : frame.blocks) {
      out += " " + difference_text(block.max) + " " + difference_text(block.rms);
      if (block.max > worst) {
        worst = block.max;
        worst_frame = frame.index;
      }
    }
    out += "\n";
  }
  out += "# max " + difference_text(worst);
  if (worst > 0) out += " (frame " + std::to_string(worst_frame) + ")";
  if (comparison.frame_count_a != comparison.frame_count_b)
    out += ", frame counts differ (" + std::to_string(comparison.frame_count_a) + " and " +
           std::to_string(comparison.frame_count_b) + ")";
  for (const FrameDifference& frame : comparison.frames)
    if (frame.time_a != frame.time_b) {
      out += ", frame times differ from frame " + std::to_string(frame.index);
      break;
    }
  out += std::string(options.rigid ? ", after rigid alignment" : "") + ": " +
         (comparison.within_tolerance ? "within" : "beyond") + " tolerance " +
         difference_text(options.tolerance) + "\n";
  return out;
}

}  // namespace shellspline::stack
