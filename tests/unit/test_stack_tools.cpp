// Library parts of the stack tools: fstack diff (with rigid alignment), point caches, the frame
// pipeline, and lta-encode's output over several frames.

#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "cl/runtime.h"
#include "common/output_file.h"
#include "fixtures.h"
#include "mesh/rigid_alignment.h"
#include "shells/descriptors.h"
#include "stack/compare.h"
#include "stack/frame_pipeline.h"
#include "stack/point_cache.h"
#include "stack_helpers.h"

using namespace shellspline;
using Catch::Matchers::Contains;

namespace {

stack::Header header_for(const test::TestMesh& m, std::vector<stack::FrameTime> times) {
  stack::Header header;
  header.vertex_count = m.positions.size() / 3;
  header.faces = m.faces;
  header.edge_count = m.topology().edge_count();
  header.frames = std::move(times);
  return header;
}

std::vector<stack::Frame> frames_of(const std::vector<std::vector<double>>& poses) {
  std::vector<stack::Frame> frames(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) frames[i].positions = poses[i];
  return frames;
}

std::uint32_t load_u32(const std::string& bytes, std::size_t offset, bool big_endian) {
  std::uint32_t value = 0;
  for (int b = 0; b < 4; ++b) {
    const auto byte = static_cast<unsigned char>(bytes.at(offset + static_cast<std::size_t>(b)));
    value |= std::uint32_t{byte} << (big_endian ? 8 * (3 - b) : 8 * b);
  }
  return value;
}

float load_float(const std::string& bytes, std::size_t offset, bool big_endian) {
  const std::uint32_t bits = load_u32(bytes, offset, big_endian);
  float value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

void export_to(const std::string& stack_path, const std::string& out_path,
               const stack::PointCacheOptions& options) {
  OutputFile out(out_path, true);
  stack::export_point_cache(stack_path, options, out.stream());
  out.commit();
}

}  // namespace

TEST_CASE("best_rigid_motion recovers rotations and translations, never a reflection", "[diff]") {
  std::mt19937 rng(9);
  const test::TestMesh m = test::bumpy_grid(5, 5);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<double> moved = test::random_rigid_motion(m.positions, rng);
    std::vector<double> aligned = moved;
    mesh::apply_rigid_motion(mesh::best_rigid_motion(moved, m.positions), aligned);
    for (std::size_t i = 0; i < aligned.size(); ++i)
      CHECK(aligned[i] == Approx(m.positions[i]).margin(1e-12));
  }
  // A mirror image is aligned by the best proper rotation, which leaves a residual.
  std::vector<double> mirrored = m.positions;
  for (std::size_t v = 0; v < mirrored.size(); v += 3) mirrored[v] = -mirrored[v];
  const mesh::RigidMotion motion = mesh::best_rigid_motion(mirrored, m.positions);
  const auto& r = motion.rotation;
  const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                     r[2] * (r[3] * r[7] - r[4] * r[6]);
  CHECK(det == Approx(1.0).epsilon(1e-12));
}

TEST_CASE("compare_stacks measures max and RMS vertex distances per frame", "[diff]") {
  test::TemporaryFolder folder;
  std::mt19937 rng(4);
  const test::TestMesh m = test::sphere(3);
  const std::vector<double> a0 = m.positions;
  const std::vector<double> a1 = test::perturbed(m.positions, 0.05, rng);
  const stack::Header header = header_for(m, {{0, true}, {5, false}});
  test::write_stack(folder.path("a.fs"), header, frames_of({a0, a1}));
  CHECK(stack::compare_stacks(folder.path("a.fs"), folder.path("a.fs"), {}).within_tolerance);

  // One vertex moved by (0.3, 0.4, 0): max 0.5, RMS 0.5 / sqrt(V).
  std::vector<double> b1 = a1;
  b1[6] += 0.3;
  b1[7] += 0.4;
  test::write_stack(folder.path("b.fs"), header, frames_of({a0, b1}));
  stack::Comparison c = stack::compare_stacks(folder.path("a.fs"), folder.path("b.fs"), {});
  REQUIRE(c.frames.size() == 2);
  CHECK(c.frames[0].blocks.at(0).max == 0.0);
  CHECK(c.frames[1].blocks.at(0).max == Approx(0.5).epsilon(1e-12));
  CHECK(c.frames[1].blocks.at(0).rms ==
        Approx(0.5 / std::sqrt(static_cast<double>(a0.size() / 3))).epsilon(1e-12));
  CHECK_FALSE(c.within_tolerance);
  stack::CompareOptions loose;
  loose.tolerance = 0.5 + 1e-9;
  CHECK(stack::compare_stacks(folder.path("a.fs"), folder.path("b.fs"), loose).within_tolerance);
  CHECK_THAT(stack::format_comparison(c, {}),
             Contains("# frame time-a time-b max-POSI rms-POSI") && Contains("beyond tolerance 0"));

  // A rigidly moved copy differs, unless aligned first.
  test::write_stack(
      folder.path("moved.fs"), header,
      frames_of({test::random_rigid_motion(a0, rng), test::random_rigid_motion(a1, rng)}));
  stack::CompareOptions rigid;
  rigid.rigid = true;
  rigid.tolerance = 1e-12;
  CHECK_FALSE(
      stack::compare_stacks(folder.path("a.fs"), folder.path("moved.fs"), {}).within_tolerance);
  c = stack::compare_stacks(folder.path("a.fs"), folder.path("moved.fs"), rigid);
  CHECK(c.within_tolerance);
  CHECK(c.frames[1].blocks[0].max < 1e-12);

  // Frame counts and times must agree too.
  test::write_stack(folder.path("short.fs"), header_for(m, {{0, true}}), frames_of({a0}));
  c = stack::compare_stacks(folder.path("a.fs"), folder.path("short.fs"), {});
  CHECK_FALSE(c.within_tolerance);
  CHECK_THAT(stack::format_comparison(c, {}), Contains("frame counts differ (2 and 1)"));
  test::write_stack(folder.path("later.fs"), header_for(m, {{0, true}, {6, false}}),
                    frames_of({a0, a1}));
  c = stack::compare_stacks(folder.path("a.fs"), folder.path("later.fs"), {});
  CHECK_FALSE(c.within_tolerance);
  CHECK_THAT(stack::format_comparison(c, {}), Contains("frame times differ from frame 1"));
}

TEST_CASE("compare_stacks needs the same kind and connectivity, and compares descriptors",
          "[diff]") {
  test::TemporaryFolder folder;
  const test::TestMesh m = test::tetrahedron();
  stack::Header header = header_for(m, {{0, true}});
  test::write_stack(folder.path("a.fs"), header, frames_of({m.positions}));
  stack::Header flipped = header;
  std::swap(flipped.faces[4], flipped.faces[5]);
  std::swap(flipped.faces[7], flipped.faces[8]);
  std::swap(flipped.faces[1], flipped.faces[2]);
  std::swap(flipped.faces[10], flipped.faces[11]);
  test::write_stack(folder.path("flipped.fs"), flipped, frames_of({m.positions}));
  CHECK_THROWS_WITH(stack::compare_stacks(folder.path("a.fs"), folder.path("flipped.fs"), {}),
                    Contains("flipped.fs: face 0 is (0 2 1) but in") && Contains("it is (0 1 2)"));

  stack::Header lta = header;
  lta.kind = stack::Kind::lta;
  stack::Frame frame;
  frame.lengths = {1, 1, 1, 1, 1, 1};
  frame.angles = {0, 0, 0, 0, 0, 0};
  frame.areas = {1, 1, 1, 1};
  test::write_stack(folder.path("a.lta"), lta, {frame});
  CHECK_THROWS_WITH(stack::compare_stacks(folder.path("a.fs"), folder.path("a.lta"), {}),
                    Contains("kind 'lta' differs"));
  frame.angles[3] = -0.25;
  frame.areas[0] = 1.5;
  test::write_stack(folder.path("b.lta"), lta, {frame});
  const stack::Comparison c = stack::compare_stacks(folder.path("a.lta"), folder.path("b.lta"), {});
  REQUIRE(c.frames[0].blocks.size() == 3);
  CHECK(c.frames[0].blocks[0].block == "LENG");
  CHECK(c.frames[0].blocks[0].max == 0);
  CHECK(c.frames[0].blocks[1].max == 0.25);
  CHECK(c.frames[0].blocks[1].rms == Approx(0.25 / std::sqrt(6.0)));
  CHECK(c.frames[0].blocks[2].max == 0.5);
}

TEST_CASE("point caches: PC2 and MDD layouts, byte by byte", "[export]") {
  test::TemporaryFolder folder;
  const test::TestMesh m = test::tetrahedron();
  std::vector<std::vector<double>> poses = {m.positions, m.positions, m.positions};
  poses[1][0] = 0.1;  // not a float: rounded
  poses[2][11] = -1e30;
  test::write_stack(folder.path("a.fs"), header_for(m, {{10, true}, {14, false}, {18, true}}),
                    frames_of(poses));

  stack::PointCacheOptions options;
  export_to(folder.path("a.fs"), folder.path("a.pc2"), options);
  const std::string pc2 = test::read_bytes(folder.path("a.pc2"));
  REQUIRE(pc2.size() == 32 + 3 * 4 * 3 * 4);
  CHECK(pc2.compare(0, 12, std::string("POINTCACHE2\0", 12)) == 0);
  CHECK(load_u32(pc2, 12, false) == 1);        // version
  CHECK(load_u32(pc2, 16, false) == 4);        // points
  CHECK(load_float(pc2, 20, false) == 10.0f);  // start frame
  CHECK(load_float(pc2, 24, false) == 4.0f);   // sample rate (frames between samples)
  CHECK(load_u32(pc2, 28, false) == 3);        // samples
  for (std::size_t s = 0; s < 3; ++s)
    for (std::size_t i = 0; i < 12; ++i)
      CHECK(load_float(pc2, 32 + 4 * (12 * s + i), false) == static_cast<float>(poses[s][i]));

  options.format = stack::PointCacheFormat::mdd;
  options.fps = 25;
  export_to(folder.path("a.fs"), folder.path("a.mdd"), options);
  const std::string mdd = test::read_bytes(folder.path("a.mdd"));
  REQUIRE(mdd.size() == 8 + 3 * 4 + 3 * 4 * 3 * 4);
  CHECK(load_u32(mdd, 0, true) == 3);
  CHECK(load_u32(mdd, 4, true) == 4);
  CHECK(load_float(mdd, 8, true) == static_cast<float>(10.0 / 25));
  CHECK(load_float(mdd, 12, true) == static_cast<float>(14.0 / 25));
  CHECK(load_float(mdd, 16, true) == static_cast<float>(18.0 / 25));
  for (std::size_t s = 0; s < 3; ++s)
    for (std::size_t i = 0; i < 12; ++i)
      CHECK(load_float(mdd, 20 + 4 * (12 * s + i), true) == static_cast<float>(poses[s][i]));

  // PC2 needs equal spacing; MDD does not. Neither takes lta stacks or values beyond float.
  test::write_stack(folder.path("uneven.fs"), header_for(m, {{0, true}, {1, false}, {3, true}}),
                    frames_of(poses));
  options.format = stack::PointCacheFormat::pc2;
  CHECK_THROWS_WITH(export_to(folder.path("uneven.fs"), folder.path("u.pc2"), options),
                    Contains("frame 2: time 3 breaks the equal spacing PC2 needs"));
  CHECK_FALSE(std::ifstream(folder.path("u.pc2")).good());  // nothing left behind
  options.format = stack::PointCacheFormat::mdd;
  CHECK_NOTHROW(export_to(folder.path("uneven.fs"), folder.path("u.mdd"), options));
  poses[1][5] = 1e300;
  test::write_stack(folder.path("huge.fs"), header_for(m, {{0, true}, {1, false}, {2, true}}),
                    frames_of(poses));
  CHECK_THROWS_WITH(export_to(folder.path("huge.fs"), folder.path("h.mdd"), options),
                    Contains("frame 1") && Contains("does not fit a float32"));
  stack::Header lta = header_for(m, {{0, true}});
  lta.kind = stack::Kind::lta;
  stack::Frame frame;
  frame.lengths.assign(6, 1.0);
  frame.angles.assign(6, 0.0);
  frame.areas.assign(4, 1.0);
  test::write_stack(folder.path("a.lta"), lta, {frame});
  CHECK_THROWS_WITH(export_to(folder.path("a.lta"), folder.path("l.mdd"), options),
                    Contains("takes a 'positions' stack"));
}

TEST_CASE("the frame pipeline keeps stack order and stops at the first failure", "[pipeline]") {
  test::TemporaryFolder folder;
  const test::TestMesh m = test::tetrahedron();
  std::vector<stack::FrameTime> times;
  std::vector<std::vector<double>> poses;
  for (int i = 0; i < 40; ++i) {
    times.push_back({i, i % 7 == 0});
    poses.push_back(test::tetrahedron_positions(1.0 + i));
  }
  test::write_stack(folder.path("in.fs"), header_for(m, times), frames_of(poses));
  for (const std::size_t workers : {1, 2, 5}) {
    INFO(workers << " workers");
    stack::Reader reader(folder.path("in.fs"));
    std::size_t expected_ordered = 0;
    {
      OutputFile out(folder.path("out.fs"), true);
      stack::Writer writer(out.stream(), reader.header());
      stack::PipelineOptions options;
      options.workers = workers;
      options.ordered = [&](std::size_t index, stack::Frame& frame) {
        CHECK(index == expected_ordered++);
        frame.positions[0] += 0.5;
      };
      stack::transform_frames(
          reader, writer,
          [&](std::size_t index, stack::Frame& in, stack::Frame& out_frame) {
            out_frame.positions.assign(in.positions.size(), static_cast<double>(index));
            out_frame.other.clear();
          },
          options);
      writer.finish();
      out.commit();
    }
    CHECK(expected_ordered == 40);
    const std::vector<stack::Frame> back = test::read_stack(folder.path("out.fs"));
    REQUIRE(back.size() == 40);
    for (std::size_t i = 0; i < 40; ++i) {
      CHECK(back[i].positions[0] == static_cast<double>(i) + 0.5);
      CHECK(back[i].positions[11] == static_cast<double>(i));
    }
  }

  // A failing transform, and a truncated input, each stop the pipeline with their error.
  for (const std::size_t workers : {1, 3}) {
    stack::Reader reader(folder.path("in.fs"));
    OutputFile out(folder.path("fail.fs"), true);
    stack::Writer writer(out.stream(), reader.header());
    stack::PipelineOptions options;
    options.workers = workers;
    std::atomic<int> calls{0};
    CHECK_THROWS_WITH(stack::transform_frames(
                          reader, writer,
                          [&](std::size_t index, stack::Frame& in, stack::Frame& out_frame) {
                            ++calls;
                            if (index == 17) throw Error(ExitCode::bad_input, "frame 17", "bad");
                            out_frame.positions = in.positions;
                          },
                          options),
                      "frame 17: bad");
    CHECK(calls < 40);
  }
  const std::string bytes = test::read_bytes(folder.path("in.fs"));
  test::write_bytes(folder.path("cut.fs"), bytes.substr(0, bytes.size() - 700));
  stack::Reader reader(folder.path("cut.fs"));
  OutputFile out(folder.path("never.fs"), true);
  stack::Writer writer(out.stream(), reader.header());
  stack::PipelineOptions options;
  options.workers = 2;
  CHECK_THROWS_WITH(stack::transform_frames(
                        reader, writer,
                        [](std::size_t, stack::Frame& in, stack::Frame& out_frame) {
                          out_frame.positions = in.positions;
                        },
                        options),
                    Contains("cut.fs") && Contains("truncated"));
}

TEST_CASE("lta-encode unwraps angles across frames and keeps keyframe positions", "[lta-encode]") {
  test::TemporaryFolder folder;
  // A strip folded ever further about its middle edge: the dihedral angle there is -fold and
  // passes -pi between frames, where a single shell's angle would jump to +pi.
  const std::vector<double> folds = {2.6, 2.9, 3.1, 3.3, 3.6, 3.9, 3.3, 2.9};
  std::vector<std::vector<double>> poses;
  std::vector<stack::FrameTime> times;
  for (std::size_t i = 0; i < folds.size(); ++i) {
    poses.push_back(test::folded_strip(4, folds[i]).positions);
    times.push_back({static_cast<std::int64_t>(3 * i), i == 0 || i == 4});
  }
  const test::TestMesh strip = test::flat_strip(4);
  test::write_stack(folder.path("fold.fs"), header_for(strip, times), frames_of(poses));
  {
    stack::Reader reader(folder.path("fold.fs"));
    OutputFile out(folder.path("fold.lta"), true);
    shells::encode_lta_stack(reader, out.stream(), opencl::Runtime::instance());
    out.commit();
  }
  stack::Header header;
  const std::vector<stack::Frame> frames = test::read_stack(folder.path("fold.lta"), &header);
  CHECK(header.kind == stack::Kind::lta);
  REQUIRE(frames.size() == folds.size());
  const mesh::Topology topology = strip.topology();
  std::size_t hinge = topology.edge_count();
  for (std::size_t e = 0; e < topology.edge_count(); ++e) {
    const auto i = topology.edge_vertices[2 * e], j = topology.edge_vertices[2 * e + 1];
    if (strip.positions[3 * i] == 2.0 && strip.positions[3 * j] == 2.0) hinge = e;
  }
  REQUIRE(hinge < topology.edge_count());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    INFO("frame " << f);
    CHECK(frames[f].angles[hinge] == Approx(-folds[f]).epsilon(1e-12));
    CHECK(frames[f].positions.empty() == !times[f].key);
    if (times[f].key) CHECK(frames[f].positions == poses[f]);
    for (std::size_t e = 0; e < topology.edge_count(); ++e) {
      CHECK(frames[f].lengths[e] > 0);
      if (e != hinge) CHECK(std::abs(frames[f].angles[e]) < 1e-12);
    }
  }

  // A degenerate triangle in a frame is named: vertex 3 halfway between vertices 0 and 2
  // makes face 0 = (0 2 3) a segment.
  poses[5][9] = 0.5 * (poses[5][0] + poses[5][6]);
  poses[5][10] = 0.5 * (poses[5][1] + poses[5][7]);
  poses[5][11] = 0.5 * (poses[5][2] + poses[5][8]);
  test::write_stack(folder.path("bad.fs"), header_for(strip, times), frames_of(poses));
  stack::Reader reader(folder.path("bad.fs"));
  OutputFile out(folder.path("bad.lta"), true);
  CHECK_THROWS_WITH(shells::encode_lta_stack(reader, out.stream(), opencl::Runtime::instance()),
                    Contains("bad.fs: frame 5: face 0 is degenerate"));
}
