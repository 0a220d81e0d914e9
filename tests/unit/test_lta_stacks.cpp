// spline-solve on stacks: keyframes copied unchanged, spline descriptors that come out <= 0
// counted and written as the format's "no target" mark, parameters and reference recorded.

#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "common/error.h"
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
  CHECK(record->time == 0);
  CHECK(record->descriptors ==
        lta::descriptor_hash(std::vector<double>(topology.edge_count(), scales[0]),
                             std::vector<double>(topology.face_count(), 0.5 * scales[0])));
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

TEST_CASE("lta-reference records survive a round trip through the header", "[lta][reference]") {
  stack::Header header;
  header.extra = {"other metadata", "lta-reference first",
                  "lta-reference-frames 0:0123456789abcdef"};

  SECTION("the old bare 'first' form has no time") {
    stack::Header old;
    old.extra = {"lta-reference first"};
    const std::optional<lta::ReferenceRecord> record = lta::read_reference_record(old);
    REQUIRE(record);
    CHECK(record->constant);
    CHECK_FALSE(record->time);
  }
  SECTION("a constant reference keeps its keyframe's time and hash") {
    lta::ReferenceRecord record;
    record.time = -3;
    record.descriptors = 0xfedcba9876543210u;
    lta::write_reference_record(header, record);
    REQUIRE(header.extra.size() == 2);  // the stale per-frame lines are gone
    CHECK(header.extra[0] == "other metadata");
    CHECK(header.extra[1] == "lta-reference first -3 fedcba9876543210");
    const std::optional<lta::ReferenceRecord> read = lta::read_reference_record(header);
    REQUIRE(read);
    CHECK(read->constant);
    CHECK(read->time == -3);
    CHECK(read->descriptors == record.descriptors);
  }
  SECTION("a per-frame reference keeps every shell's hash, over several lines") {
    lta::ReferenceRecord record;
    record.constant = false;
    record.fingerprint = "00000000000000ff";
    record.name = "ref.fs";
    for (std::int64_t t = 0; t < 5000; ++t)
      record.shells.emplace_back(2 * t, static_cast<std::uint64_t>(t) * 0x9e3779b97f4a7c15u);
    lta::write_reference_record(header, record);
    REQUIRE(header.extra.size() == 4);
    CHECK(header.extra[1] == "lta-reference stack 00000000000000ff ref.fs");
    const std::optional<lta::ReferenceRecord> read = lta::read_reference_record(header);
    REQUIRE(read);
    CHECK_FALSE(read->constant);
    CHECK(read->name == "ref.fs");
    CHECK(read->shells == record.shells);
  }
  SECTION("malformed records are rejected") {
    for (const char* line : {"lta-reference first 0", "lta-reference first x 0123456789abcdef",
                             "lta-reference first 0 0123456789ABCDEF", "lta-reference stack 12"}) {
      stack::Header bad;
      bad.extra = {line};
      CHECK_THROWS_AS(lta::read_reference_record(bad), Error);
    }
    stack::Header unordered;
    unordered.extra = {"lta-reference stack 0123456789abcdef ref.fs",
                       "lta-reference-frames 1:0123456789abcdef 1:0123456789abcdef"};
    CHECK_THROWS_AS(lta::read_reference_record(unordered), Error);
    CHECK_THROWS_AS(lta::read_reference_record(header), Error);  // frames of a constant one
  }
}

TEST_CASE("reference hashes see every value and nothing else", "[lta][reference]") {
  const std::vector<double> shell = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0};
  std::vector<double> moved = shell;
  moved[4] = std::nextafter(moved[4], 10.0);
  CHECK(lta::shell_hash(shell) == lta::shell_hash(std::vector<double>(shell)));
  CHECK(lta::shell_hash(shell) != lta::shell_hash(moved));
  const std::vector<double> lengths = {1.0, 2.0}, areas = {3.0};
  CHECK(lta::descriptor_hash(lengths, areas) != lta::descriptor_hash(areas, lengths));
  CHECK(lta::descriptor_hash(lengths, areas) != lta::descriptor_hash(lengths, {3.5}));
}
