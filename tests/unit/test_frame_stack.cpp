// The frame-stack format: round trips, the writer against a byte-level builder that follows
// docs/frame-stack.md, and every rejection listed under "What readers reject", each with its
// message.

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/invocation.h"
#include "common/output_file.h"
#include "fixtures.h"
#include "stack/edit.h"
#include "stack_helpers.h"

using namespace shellspline;
using Catch::Matchers::Contains;

namespace {

/// A positions stack with every optional header field set.
stack::Header rich_header() {
  stack::Header header;
  header.kind = stack::Kind::positions;
  header.vertex_count = 4;
  header.edge_count = 6;
  header.faces = test::tetrahedron_faces();
  header.fixed = {0, 2};
  header.period = 12;
  header.frames = {{0, true}, {4, false}, {8, true}};
  header.params = {{"mu", 1.0}, {"lambda", 0.1}, {"eta", 1e-3}, {"sigma", 0.30000000000000004}};
  header.stages = {"fstack 0.0.9 pack 'a b.ply' c.ply"};
  header.extra = {"note made by a newer tool", "source-mesh cactus 5.2k"};
  return header;
}

std::vector<stack::Frame> tetrahedron_frames(std::size_t count) {
  std::vector<stack::Frame> frames(count);
  for (std::size_t i = 0; i < count; ++i)
    frames[i].positions = test::tetrahedron_positions(1.0 + 0.1 * static_cast<double>(i) + 1e-17);
  return frames;
}

/// `bytes` with the byte at `offset` changed.
std::string flipped(std::string bytes, std::size_t offset) {
  bytes.at(offset) = static_cast<char>(bytes[offset] ^ 0x20);
  return bytes;
}

std::size_t offset_of(const std::string& bytes, const std::string& what, std::size_t from = 0) {
  const std::size_t found = bytes.find(what, from);
  REQUIRE(found != std::string::npos);
  return found;
}

}  // namespace

TEST_CASE("positions stacks round-trip with every header field", "[stack]") {
  test::TemporaryFolder folder;
  const stack::Header header = rich_header();
  const std::vector<stack::Frame> frames = tetrahedron_frames(3);
  test::write_stack(folder.path("a.fs"), header, frames);

  stack::Header read;
  const std::vector<stack::Frame> back = test::read_stack(folder.path("a.fs"), &read);
  CHECK(read.kind == header.kind);
  CHECK(read.vertex_count == header.vertex_count);
  CHECK(read.edge_count == header.edge_count);
  CHECK(read.faces == header.faces);
  CHECK(read.fixed == header.fixed);
  CHECK(read.period == header.period);
  CHECK(read.params == header.params);  // 17 digits: exact
  CHECK(read.extra == header.extra);
  REQUIRE(read.frames.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(read.frames[i].time == header.frames[i].time);
    CHECK(read.frames[i].key == header.frames[i].key);
    CHECK(back[i].positions == frames[i].positions);  // bit for bit
  }
  // The writer appends its own stage to the provenance.
  REQUIRE(read.stages.size() == 2);
  CHECK(read.stages[0] == header.stages[0]);
  CHECK(read.stages[1] == invocation_stage());
}

TEST_CASE("lta stacks round-trip, with positions on keyframes and unknown blocks", "[stack]") {
  test::TemporaryFolder folder;
  stack::Header header = rich_header();
  header.kind = stack::Kind::lta;
  header.period.reset();
  std::vector<stack::Frame> frames(3);
  for (std::size_t i = 0; i < 3; ++i) {
    const double s = static_cast<double>(i);
    frames[i].lengths = {1, 2, 3, 4, 5 + s, 6};
    frames[i].angles = {0.5, -0.25, 0, 3.1, -3.1 - s, 1e-300};
    frames[i].areas = {0.1, 0.2, 0.3, 0.4 * s + 0.1};
    if (header.frames[i].key) frames[i].positions = test::tetrahedron_positions(1 + s);
    frames[i].other = {{{'W', 'G', 'H', 'T'}, {1.5, -2.5}}, {{'E', 'M', 'P', 'T'}, {}}};
  }
  test::write_stack(folder.path("a.lta"), header, frames);
  stack::Header read;
  const std::vector<stack::Frame> back = test::read_stack(folder.path("a.lta"), &read);
  CHECK(read.kind == stack::Kind::lta);
  CHECK_FALSE(read.period);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(back[i].positions == frames[i].positions);
    CHECK(back[i].lengths == frames[i].lengths);
    CHECK(back[i].angles == frames[i].angles);
    CHECK(back[i].areas == frames[i].areas);
    REQUIRE(back[i].other.size() == 2);
    CHECK(back[i].other[0].tag == frames[i].other[0].tag);
    CHECK(back[i].other[0].values == frames[i].other[0].values);
    CHECK(back[i].other[1].tag == frames[i].other[1].tag);  // an empty unknown block survives
    CHECK(back[i].other[1].values.empty());
  }
}

TEST_CASE("the writer produces exactly the bytes docs/frame-stack.md describes", "[stack]") {
  test::TemporaryFolder folder;
  stack::Header header;
  header.vertex_count = 4;
  header.edge_count = 6;
  header.faces = test::tetrahedron_faces();
  header.frames = {{0, true}, {1, false}};
  test::write_stack(folder.path("a.fs"), header,
                    {stack::Frame{test::tetrahedron_positions(1.0), {}, {}, {}, {}},
                     stack::Frame{test::tetrahedron_positions(2.0), {}, {}, {}, {}}});
  const std::string expected = test::tetrahedron_stack_bytes("stage " + invocation_stage() + "\n");
  CHECK(test::read_bytes(folder.path("a.fs")) == expected);
  // The text header can be read with head -c.
  CHECK(expected.compare(0, 16, "shellstack 1.0\nk") == 0);
}

TEST_CASE("a newer minor version and unknown metadata are read and passed through", "[stack]") {
  test::TemporaryFolder folder;
  std::string bytes = test::tetrahedron_stack_bytes("future-key 1 2 3\nx-tool-note   spaced  \n");
  bytes.replace(0, 14, "shellstack 1.7");
  bytes = test::header_bytes(bytes.substr(0, bytes.find("CONN")), test::tetrahedron_faces(), {}) +
          bytes.substr(bytes.find("FRAM"));
  test::write_bytes(folder.path("new.fs"), bytes);
  stack::Header header;
  test::read_stack(folder.path("new.fs"), &header);
  CHECK(header.extra == std::vector<std::string>{"future-key 1 2 3", "x-tool-note   spaced  "});

  // cat and select keep the metadata lines and unknown blocks.
  stack::Header with_blocks = rich_header();
  with_blocks.period.reset();
  std::vector<stack::Frame> frames = tetrahedron_frames(3);
  for (stack::Frame& frame : frames) frame.other = {{{'X', 'T', 'R', 'A'}, {42.0}}};
  test::write_stack(folder.path("blocks.fs"), with_blocks, frames);
  for (const std::string name : {"cat", "select"}) {
    const std::string out_path = folder.path(name + std::string(".fs"));
    {
      OutputFile out(out_path, true);
      if (std::string(name) == "cat") {
        stack::concatenate({folder.path("blocks.fs")}, out.stream());
      } else {
        stack::select(folder.path("blocks.fs"), stack::parse_selection("1:"), out.stream());
      }
      out.commit();
    }
    stack::Header read;
    const std::vector<stack::Frame> back = test::read_stack(out_path, &read);
    CHECK(read.extra == with_blocks.extra);
    REQUIRE(!back.empty());
    for (const stack::Frame& frame : back) {
      REQUIRE(frame.other.size() == 1);
      CHECK(frame.other[0].values == std::vector<double>{42.0});
    }
  }
}

TEST_CASE("readers reject a bad magic word and an unknown major version", "[stack][reject]") {
  test::TemporaryFolder folder;
  const std::string good = test::tetrahedron_stack_bytes();
  CHECK(test::rejection_of_bytes(good, folder).empty());
  CHECK_THAT(test::rejection_of_bytes("P6\n640 480\n255\n" + good, folder),
             Contains("input.fs") && Contains("bad magic"));
  CHECK_THAT(test::rejection_of_bytes("shellstock 1.0\n" + good.substr(15), folder),
             Contains("bad magic"));
  CHECK_THAT(test::rejection_of_bytes("", folder), Contains("empty input"));
  std::string major = good;
  major.replace(0, 14, "shellstack 2.0");
  CHECK_THAT(test::rejection_of_bytes(major, folder), Contains("unsupported format version 2.0"));
  major.replace(0, 14, "shellstack 1.x");
  CHECK_THAT(test::rejection_of_bytes(major, folder), Contains("format version"));
}

TEST_CASE("readers reject missing, repeated and malformed header keys", "[stack][reject]") {
  test::TemporaryFolder folder;
  const std::string text = test::tetrahedron_header_text();
  const auto with_text = [&](const std::string& header_text) {
    return test::header_bytes(header_text + "end\n", test::tetrahedron_faces(), {}) +
           test::frame_bytes(0, {{"POSI", test::tetrahedron_positions(1.0)}}) +
           test::frame_bytes(1, {{"POSI", test::tetrahedron_positions(2.0)}}) + test::end_bytes(2);
  };
  const auto without = [&](const std::string& line) {
    std::string t = text;
    t.erase(offset_of(t, line), line.size());
    return t;
  };
  for (const std::string key : {"kind", "vertices", "faces", "edges", "fixed"}) {
    const std::size_t begin = offset_of(text, "\n" + key + " ") + 1;
    const std::string line = text.substr(begin, text.find('\n', begin) - begin + 1);
    CHECK_THAT(test::rejection_of_bytes(with_text(without(line)), folder),
               Contains("missing '" + key + "'"));
    CHECK_THAT(test::rejection_of_bytes(with_text(text + line), folder),
               Contains("'" + key + "' is repeated"));
  }
  CHECK_THAT(test::rejection_of_bytes(with_text(without("frames 2\n")), folder),
             Contains("'frame' before 'frames'"));
  CHECK_THAT(test::rejection_of_bytes(with_text(text + "frame 5\n"), folder),
             Contains("more 'frame' lines"));
  CHECK_THAT(test::rejection_of_bytes(with_text(without("frame 1\n")), folder),
             Contains("'frames 2' but 1 'frame' lines"));
  std::string bad_count = text;
  bad_count.replace(offset_of(bad_count, "vertices 4"), 10, "vertices 4x");
  CHECK_THAT(test::rejection_of_bytes(with_text(bad_count), folder),
             Contains("header line 3") && Contains("'4x' is not a count"));
  std::string bad_kind = text;
  bad_kind.replace(offset_of(bad_kind, "kind positions"), 14, "kind velocities");
  CHECK_THAT(test::rejection_of_bytes(with_text(bad_kind), folder), Contains("unknown kind"));
  CHECK_THAT(test::rejection_of_bytes(with_text(text + " indented line\n"), folder),
             Contains("malformed line"));
  CHECK_THAT(test::rejection_of_bytes(with_text(text + "Capital key\n"), folder),
             Contains("malformed line"));
  CHECK_THAT(test::rejection_of_bytes(with_text(text + "stage\n"), folder),
             Contains("'stage' takes"));
  CHECK_THAT(test::rejection_of_bytes(with_text(text + "param mu 1e999\n"), folder),
             Contains("is not a finite number"));
  CHECK_THAT(test::rejection_of_bytes(with_text(text + "param mu nan\n"), folder),
             Contains("is not a finite number"));
  CHECK_THAT(test::rejection_of_bytes(with_text(text + "param mu 1\nparam mu 2\n"), folder),
             Contains("param 'mu' is repeated"));
  std::string end_with_value = with_text(text);
  end_with_value.replace(offset_of(end_with_value, "end\n"), 4, "end 1\n");
  CHECK_THAT(test::rejection_of_bytes(end_with_value, folder), Contains("'end' takes 0 value"));
}

TEST_CASE("readers reject frame times that do not increase or leave the period",
          "[stack][reject]") {
  test::TemporaryFolder folder;
  std::string text = test::tetrahedron_header_text();
  text.replace(offset_of(text, "frame 1\n"), 8, "frame 0\n");
  const auto stack_with = [&](const std::string& header_text) {
    return test::header_bytes(header_text + "end\n", test::tetrahedron_faces(), {}) +
           test::frame_bytes(0, {{"POSI", test::tetrahedron_positions(1.0)}}) +
           test::frame_bytes(1, {{"POSI", test::tetrahedron_positions(2.0)}}) + test::end_bytes(2);
  };
  CHECK_THAT(test::rejection_of_bytes(stack_with(text), folder),
             Contains("frame 1: time 0 is not after the previous frame's time 0"));
  std::string periodic = test::tetrahedron_header_text() + "period 1\n";
  CHECK_THAT(test::rejection_of_bytes(stack_with(periodic), folder),
             Contains("frame time 1 is outside the period 0..0"));
}

TEST_CASE("readers reject connectivity, edge counts and fixed vertices that do not fit",
          "[stack][reject]") {
  test::TemporaryFolder folder;
  const std::string text = test::tetrahedron_header_text();
  const auto stack_with = [&](const std::string& header_text, std::vector<std::uint32_t> faces,
                              std::vector<std::uint32_t> fixed) {
    return test::header_bytes(header_text + "end\n", faces, fixed) +
           test::frame_bytes(0, {{"POSI", test::tetrahedron_positions(1.0)}}) +
           test::frame_bytes(1, {{"POSI", test::tetrahedron_positions(2.0)}}) + test::end_bytes(2);
  };
  std::vector<std::uint32_t> faces = test::tetrahedron_faces();
  faces[4] = 7;
  CHECK_THAT(test::rejection_of_bytes(stack_with(text, faces, {}), folder),
             Contains("face 1 has vertex index 7 but the mesh has 4 vertices"));
  std::string edges = text;
  edges.replace(offset_of(edges, "edges 6"), 7, "edges 5");
  CHECK_THAT(test::rejection_of_bytes(stack_with(edges, test::tetrahedron_faces(), {}), folder),
             Contains("edges: 5 but the faces have 6"));
  std::string fixed = text;
  fixed.replace(offset_of(fixed, "fixed 0"), 7, "fixed 2");
  CHECK_THAT(test::rejection_of_bytes(stack_with(fixed, test::tetrahedron_faces(), {1, 9}), folder),
             Contains("fixed: vertex 9 is out of range"));
  CHECK_THAT(test::rejection_of_bytes(stack_with(fixed, test::tetrahedron_faces(), {2, 1}), folder),
             Contains("fixed: indices are not strictly increasing"));
  CHECK_THAT(test::rejection_of_bytes(stack_with(fixed, test::tetrahedron_faces(), {1}), folder),
             Contains("fixed-vertex section: 1 vertices but the header says 2"));
  std::string more_faces = text;
  more_faces.replace(offset_of(more_faces, "faces 4"), 7, "faces 5");
  CHECK_THAT(
      test::rejection_of_bytes(stack_with(more_faces, test::tetrahedron_faces(), {}), folder),
      Contains("connectivity section: 4 faces but the header says 5"));
  std::string many_vertices = text;
  many_vertices.replace(offset_of(many_vertices, "vertices 4"), 10, "vertices 13");
  CHECK_THAT(
      test::rejection_of_bytes(stack_with(many_vertices, test::tetrahedron_faces(), {}), folder),
      Contains("vertices: 13 cannot all be in the 4 faces"));
  // A triangle soup that is not a manifold mesh (an edge with three faces).
  std::string fan = text;
  fan.replace(offset_of(fan, "faces 4"), 7, "faces 3");
  CHECK_THAT(test::rejection_of_bytes(stack_with(fan, {0, 1, 2, 1, 0, 3, 0, 1, 3}, {}), folder),
             Contains("connectivity") && Contains("three or more faces"));
}

TEST_CASE("readers reject counts that do not fit the data, before allocating", "[stack][reject]") {
  test::TemporaryFolder folder;
  // A header claiming 2^40 faces, on a file and on a pipe: rejected from the header alone.
  std::string text = test::tetrahedron_header_text();
  text.replace(offset_of(text, "faces 4"), 7, "faces 1099511627776");
  std::string claim = text + "end\nCONN";
  test::put(claim, std::uint64_t{1} << 40);
  const auto start = std::chrono::steady_clock::now();
  CHECK_THAT(test::rejection_of_bytes(claim, folder),
             Contains("faces: 1099511627776 is more than this build supports"));

  // Counts the file cannot hold are found from its size.
  text = test::tetrahedron_header_text();
  text.replace(offset_of(text, "faces 4"), 7, "faces 100000000");
  text.replace(offset_of(text, "vertices 4"), 10, "vertices 3");
  claim = text + "end\nCONN";
  test::put(claim, std::uint64_t{100000000});
  claim += std::string(64, '\0');
  CHECK_THAT(test::rejection_of_bytes(claim, folder),
             Contains("connectivity section: 300000000 values do not fit the 64 bytes left"));

  // On a pipe the reader cannot know the size: it grows its buffer with the data received and
  // fails at the end of the data, without reserving the 1.2 GB the header claims.
  rusage before{};
  getrusage(RUSAGE_SELF, &before);
  const std::string pipe = test::pipe_with(claim);
  CHECK_THAT(test::rejection(pipe),
             Contains("truncated: the data ends inside connectivity section"));
  test::close_pipe(pipe);
  rusage after{};
  getrusage(RUSAGE_SELF, &after);
  CHECK(after.ru_maxrss - before.ru_maxrss < 64 * 1024);  // KiB
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(5));

  // A frame block claiming more values than the file holds.
  std::string bytes = test::tetrahedron_stack_bytes();
  const std::size_t first_frame = offset_of(bytes, "FRAM");
  std::string frame = "FRAM";
  test::put(frame, std::uint64_t{0});
  test::put(frame, std::uint32_t{1});
  frame += "XTRA";
  test::put(frame, std::uint64_t{1} << 27);
  CHECK_THAT(test::rejection_of_bytes(bytes.substr(0, first_frame) + frame, folder),
             Contains("frame 0 block XTRA: 134217728 values do not fit the 0 bytes left"));
}

TEST_CASE("readers reject header, frame and end checksums that do not match", "[stack][reject]") {
  test::TemporaryFolder folder;
  const std::string bytes = test::tetrahedron_stack_bytes("note checked\n");
  CHECK_THAT(test::rejection_of_bytes(flipped(bytes, offset_of(bytes, "checked")), folder),
             Contains("header checksum mismatch"));
  CHECK_THAT(test::rejection_of_bytes(flipped(bytes, offset_of(bytes, "CONN") + 14), folder),
             Contains("header checksum mismatch"));
  const std::size_t second_frame = offset_of(bytes, "FRAM", offset_of(bytes, "FRAM") + 1);
  CHECK_THAT(test::rejection_of_bytes(flipped(bytes, second_frame + 40), folder),
             Contains("input.fs: frame 1: checksum mismatch"));
  CHECK_THAT(test::rejection_of_bytes(flipped(bytes, bytes.size() - 3), folder),
             Contains("end record: checksum mismatch"));
  // Every single flipped byte is caught, wherever it is.
  for (std::size_t offset = 0; offset < bytes.size(); ++offset) {
    INFO("flipped byte at offset " << offset);
    test::write_bytes(folder.path("flipped.fs"), flipped(bytes, offset));
    CHECK_FALSE(test::rejection(folder.path("flipped.fs")).empty());
  }
}

TEST_CASE("readers reject frame records with a wrong index, block or value", "[stack][reject]") {
  test::TemporaryFolder folder;
  const std::string header =
      test::header_bytes(test::tetrahedron_header_text() + "end\n", test::tetrahedron_faces(), {});
  const std::string frame0 = test::frame_bytes(0, {{"POSI", test::tetrahedron_positions(1.0)}});
  const std::string frame1 = test::frame_bytes(1, {{"POSI", test::tetrahedron_positions(2.0)}});
  const auto stack_with = [&](const std::string& second) {
    return header + frame0 + second + test::end_bytes(2);
  };
  CHECK_THAT(
      test::rejection_of_bytes(
          stack_with(test::frame_bytes(0, {{"POSI", test::tetrahedron_positions(2.0)}})), folder),
      Contains("frame 1: record holds frame index 0"));
  CHECK_THAT(test::rejection_of_bytes(stack_with(test::frame_bytes(1, {{"XTRA", {1.0}}})), folder),
             Contains("frame 1: missing POSI block"));
  CHECK_THAT(
      test::rejection_of_bytes(stack_with(test::frame_bytes(1, {{"POSI", {1, 2, 3}}})), folder),
      Contains("frame 1: block POSI: 3 values, expected 12"));
  CHECK_THAT(test::rejection_of_bytes(
                 stack_with(test::frame_bytes(1, {{"POSI", test::tetrahedron_positions(2.0)},
                                                  {"POSI", test::tetrahedron_positions(2.0)}})),
                 folder),
             Contains("frame 1: block POSI: repeated block"));
  std::vector<double> with_nan = test::tetrahedron_positions(2.0);
  with_nan[7] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THAT(
      test::rejection_of_bytes(stack_with(test::frame_bytes(1, {{"POSI", with_nan}})), folder),
      Contains("frame 1: positions: value 7 is not finite"));
  with_nan[7] = -std::numeric_limits<double>::infinity();
  CHECK_THAT(
      test::rejection_of_bytes(stack_with(test::frame_bytes(1, {{"POSI", with_nan}})), folder),
      Contains("frame 1: positions: value 7 is not finite"));
  std::string many_blocks = "FRAM";
  test::put(many_blocks, std::uint64_t{1});
  test::put(many_blocks, std::uint32_t{65});
  CHECK_THAT(test::rejection_of_bytes(header + frame0 + many_blocks, folder),
             Contains("frame 1: 65 blocks (at most 64)"));
  std::string bad_tag = stack_with(frame1);
  bad_tag.replace(offset_of(bad_tag, "FRAM", header.size() + 1), 4, "FRAX");
  CHECK_THAT(test::rejection_of_bytes(bad_tag, folder), Contains("frame 1: bad record tag 'FRAX'"));

  // lta frames need lengths, angles and areas; unwrapped angles are fine, non-finite ones not.
  std::string lta_text = test::tetrahedron_header_text();
  lta_text.replace(offset_of(lta_text, "positions"), 9, "lta");
  const std::string lta_header =
      test::header_bytes(lta_text + "end\n", test::tetrahedron_faces(), {});
  const std::vector<double> six(6, 1.0), four(4, 0.5);
  const std::string lta0 =
      test::frame_bytes(0, {{"LENG", six}, {"ANGL", {9, 9, 9, 9, 9, 9}}, {"AREA", four}});
  CHECK(test::rejection_of_bytes(
            lta_header + lta0 +
                test::frame_bytes(1, {{"LENG", six}, {"ANGL", six}, {"AREA", four}}) +
                test::end_bytes(2),
            folder)
            .empty());
  CHECK_THAT(test::rejection_of_bytes(
                 lta_header + lta0 + test::frame_bytes(1, {{"LENG", six}, {"AREA", four}}), folder),
             Contains("frame 1: missing ANGL block"));
  CHECK_THAT(test::rejection_of_bytes(
                 lta_header + lta0 +
                     test::frame_bytes(1, {{"LENG", six}, {"ANGL", six}, {"AREA", {1, 1, 1}}}),
                 folder),
             Contains("frame 1: block AREA: 3 values, expected 4"));
  CHECK_THAT(
      test::rejection_of_bytes(
          lta_header + lta0 +
              test::frame_bytes(
                  1, {{"LENG", six}, {"ANGL", {0, 0, std::nan(""), 0, 0, 0}}, {"AREA", four}}),
          folder),
      Contains("frame 1: angles: value 2 is not finite"));
}

TEST_CASE("readers reject truncation at every byte, and trailing bytes", "[stack][reject]") {
  test::TemporaryFolder folder;
  const std::string bytes = test::tetrahedron_stack_bytes("note truncated\n");
  for (std::size_t length = 0; length < bytes.size(); ++length) {
    INFO("stack cut to " << length << " of " << bytes.size() << " bytes");
    const std::string message = test::rejection_of_bytes(bytes.substr(0, length), folder);
    CHECK_THAT(message,
               Contains("input.fs") && Contains(length == 0 ? "empty input" : "truncated"));
  }
  CHECK_THAT(test::rejection_of_bytes(bytes + "x", folder),
             Contains("trailing bytes after the end record"));
  CHECK_THAT(test::rejection_of_bytes(bytes + bytes, folder),
             Contains("trailing bytes after the end record"));
}

TEST_CASE("readers reject end records that do not match the frames", "[stack][reject]") {
  test::TemporaryFolder folder;
  const std::string bytes = test::tetrahedron_stack_bytes();
  const std::string body = bytes.substr(0, bytes.size() - 20);
  CHECK_THAT(test::rejection_of_bytes(body + test::end_bytes(3), folder),
             Contains("end record: 3 frames but the header lists 2"));
  const std::size_t second_frame = offset_of(bytes, "FRAM", offset_of(bytes, "FRAM") + 1);
  CHECK_THAT(test::rejection_of_bytes(bytes.substr(0, second_frame) + test::end_bytes(1), folder),
             Contains("truncated: the end record comes after 1 of 2 frames"));
  CHECK_THAT(test::rejection_of_bytes(
                 body + test::frame_bytes(2, {{"POSI", test::tetrahedron_positions(1.0)}}) +
                     test::end_bytes(3),
                 folder),
             Contains("more frame records than the 2 frames the header lists"));
}

TEST_CASE("tools reject a kind they cannot take", "[stack][reject]") {
  test::TemporaryFolder folder;
  test::write_bytes(folder.path("a.fs"), test::tetrahedron_stack_bytes());
  stack::Reader reader(folder.path("a.fs"));
  CHECK_NOTHROW(reader.require_kind(stack::Kind::positions));
  try {
    reader.require_kind(stack::Kind::lta);
    FAIL("accepted the wrong kind");
  } catch (const Error& error) {
    CHECK(error.code() == ExitCode::bad_input);
    CHECK_THAT(error.what(), Contains("a.fs") && Contains("takes a 'lta' stack, not 'positions'"));
  }
}

TEST_CASE("a refused frame leaves no bytes of its record, wherever the bad value is", "[stack]") {
  // The writer checks values in pieces as it hashes them (2048 at a time): a bad value far
  // into a later block must still be found before anything of the frame is written.
  test::TemporaryFolder folder;
  const test::TestMesh grid = test::bumpy_grid(60, 60);
  const mesh::Topology topology = grid.topology();
  stack::Header header;
  header.kind = stack::Kind::lta;
  header.vertex_count = topology.vertex_count;
  header.edge_count = topology.edge_count();
  header.faces = grid.faces;
  header.frames = {{0, false}, {1, false}};
  stack::Frame frame;
  frame.lengths.assign(topology.edge_count(), 1.0);
  frame.angles.assign(topology.edge_count(), 0.0);
  frame.areas.assign(topology.face_count(), 0.5);
  REQUIRE(frame.areas.size() > 2 * 2048);
  stack::Frame bad = frame;
  bad.areas[2048 + 5] = std::numeric_limits<double>::quiet_NaN();
  const std::string path = folder.path("w.fs");
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  REQUIRE(fd >= 0);
  OutputStream out(fd, path);
  stack::Writer writer(out, header);
  writer.write(frame);
  out.flush();
  const off_t after_first = ::lseek(fd, 0, SEEK_END);
  try {
    writer.write(bad);
    FAIL("the writer accepted a NaN area");
  } catch (const Error& error) {
    CHECK_THAT(error.what(),
               Contains("frame 1") && Contains("block AREA: value 2053 is not finite"));
  }
  out.flush();
  CHECK(::lseek(fd, 0, SEEK_END) == after_first);
  ::close(fd);
}

TEST_CASE("writers refuse what readers would reject", "[stack]") {
  test::TemporaryFolder folder;
  std::string bytes;
  const auto refuses = [&](const stack::Header& header, const stack::Frame& frame,
                           const std::string& message) {
    try {
      test::write_stack(folder.path("w.fs"), header, {frame});
      FAIL("the writer accepted it");
    } catch (const Error& error) {
      CHECK_THAT(error.what(), Contains(message));
    }
  };
  stack::Header header;
  header.vertex_count = 4;
  header.edge_count = 6;
  header.faces = test::tetrahedron_faces();
  header.frames = {{0, true}};
  stack::Frame frame;
  frame.positions = test::tetrahedron_positions(1.0);
  stack::Frame bad = frame;
  bad.positions[3] = std::numeric_limits<double>::infinity();
  refuses(header, bad, "value 3 is not finite");
  bad = frame;
  bad.positions.pop_back();
  refuses(header, bad, "block POSI has 11 values, expected 12");
  stack::Header bad_header = header;
  bad_header.extra = {"kind lta"};
  refuses(bad_header, frame, "metadata line 'kind lta' is malformed");
  bad_header.extra = {"two\nlines"};
  refuses(bad_header, frame, "is malformed");
  bad_header = header;
  bad_header.params = {{"mu", 1.0}, {"mu", 2.0}};
  refuses(bad_header, frame, "param mu: repeated");
  bad_header = header;
  bad_header.frames = {{3, true}, {3, false}};
  refuses(bad_header, frame, "frame 1: time 3 is not after");
  bad_header = header;
  bad_header.faces[0] = 4;
  refuses(bad_header, frame, "face 0 has vertex index 4");
}
