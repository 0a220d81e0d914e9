// spline-solve on stacks: keyframes copied unchanged, spline descriptors that come out <= 0
// counted and written as the format's "no target" mark, parameters and reference recorded.

#include <catch2/catch.hpp>

#include <unistd.h>

#include <cstdlib>
#include <string>

#include "common/output_file.h"
#include "fixtures.h"
#include "lta/reference.h"
#include "lta/spline_solve.h"
#include "stack/frame_stack.h"

using namespace shellspline;

namespace {

/// A temporary file path, removed at the end of the scope.
struct TemporaryFile {
  std::string path;
  TemporaryFile() {
    char name[] = "/tmp/shellspline-test-XXXXXX";
    const int fd = mkstemp(name);
    REQUIRE(fd >= 0);
    close(fd);
    path = name;
  }
  ~TemporaryFile() { std::remove(path.c_str()); }
};

}  // namespace

TEST_CASE("spline-solve marks lengths and areas that come out <= 0", "[lta][spline]") {
  // Keyframe descriptors (they need not belong to a shell): lengths and areas that drop
  // sharply and come back quickly, so that the natural spline undershoots below zero.
  const test::TestMesh mesh = test::flat_strip(3);
  const mesh::Topology topology = mesh.topology();
  stack::Header header;
  header.kind = stack::Kind::lta;
  header.vertex_count = topology.vertex_count;
  header.faces = topology.faces;
  header.edge_count = topology.edge_count();
  const std::int64_t times[] = {0, 10, 12};
  const double scales[] = {1.0, 0.02, 1.0};
  for (const std::int64_t t : times) header.frames.push_back({t, true});
  TemporaryFile keys_file, spline_file;
  {
    OutputFile out(keys_file.path, true);
    stack::Writer writer(out.stream(), header);
    for (const double scale : scales) {
      stack::Frame frame;
      frame.lengths.assign(topology.edge_count(), scale);
      frame.angles.assign(topology.edge_count(), 0.0);
      frame.areas.assign(topology.face_count(), 0.5 * scale);
      writer.write(frame);
    }
    writer.finish();
    out.commit();
  }
  stack::Reader keys(keys_file.path);
  lta::SplineSolveOptions options;
  options.parameters.eta = 0.25;
  lta::SplineSolveSummary summary;
  {
    OutputFile out(spline_file.path, true);
    summary = lta::solve_lta_spline(keys, options, out.stream());
    out.commit();
  }
  CHECK(summary.frames == 13);
  CHECK(summary.keyframes == 3);
  CHECK(summary.nonpositive_lengths > 0);
  CHECK(summary.nonpositive_areas > 0);
  REQUIRE_FALSE(summary.frames_with_nonpositive.empty());

  stack::Reader spline(spline_file.path);
  CHECK(spline.header().param("eta") == 0.25);
  const std::optional<lta::ReferenceRecord> record = lta::read_reference_record(spline.header());
  REQUIRE(record);
  CHECK(record->constant);
  std::size_t nonpositive = 0;
  stack::Frame frame;
  while (spline.next(frame)) {
    const stack::FrameTime& time = spline.header().frames[spline.frames_read() - 1];
    for (const double l : frame.lengths) nonpositive += l <= 0.0;
    for (const double a : frame.areas) nonpositive += a <= 0.0;
    if (time.key) {
      const std::size_t j = time.time == 0 ? 0 : time.time == 10 ? 1 : 2;
      CHECK(frame.lengths == std::vector<double>(topology.edge_count(), scales[j]));
    }
  }
  CHECK(nonpositive == summary.nonpositive_lengths + summary.nonpositive_areas);
}
