// Simultaneous decimation (lib/multires): quadrics, one connectivity for all shells, the vertex
// count asked for, no flipped or needle triangles in any shell, planar patches, fixed and
// boundary vertices, determinism, and the hierarchy line.

#include <omp.h>
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "cl/element_shim.h"
#include "common/error.h"
#include "fixtures.h"
#include "mesh/synthetic.h"
#include "multires/decimate.h"
#include "multires/hierarchy.h"
#include "multires/quadrics.h"
#include "multires/triangle_quality.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_geometry.h"
#include "element_quadric.h"
SHELLSPLINE_ELEMENT_HEADER_END

using namespace shellspline;
using element::double3;

namespace {

double3 at(const std::vector<double>& x, std::uint32_t v) {
  return element::vload3(v, x.data());
}

/// The sphere of radius 1 in three poses: itself, stretched, and twisted about z.
std::vector<std::vector<double>> sphere_poses(const std::vector<double>& sphere) {
  std::vector<double> stretched = sphere, twisted = sphere;
  for (std::size_t v = 0; v < sphere.size() / 3; ++v) {
    stretched[3 * v] *= 1.6;
    stretched[3 * v + 2] *= 0.7;
    const double angle = 0.8 * sphere[3 * v + 2];
    twisted[3 * v] = std::cos(angle) * sphere[3 * v] - std::sin(angle) * sphere[3 * v + 1];
    twisted[3 * v + 1] = std::sin(angle) * sphere[3 * v] + std::cos(angle) * sphere[3 * v + 1];
  }
  return {sphere, stretched, twisted};
}

multires::Decimation decimate(const test::TestMesh& mesh,
                              const std::vector<std::vector<double>>& poses, std::size_t target,
                              const std::vector<std::uint32_t>& fixed = {},
                              bool keep_fixed = false) {
  multires::DecimationOptions options;
  options.target_vertices = target;
  options.keep_fixed = keep_fixed;
  return multires::decimate(mesh.topology(), poses, fixed, options, opencl::Runtime::instance());
}

double total_area(const std::vector<std::uint32_t>& faces, const std::vector<double>& x) {
  double area = 0;
  for (std::size_t f = 0; f < faces.size() / 3; ++f)
    area += element::ss_triangle_area(at(x, faces[3 * f]), at(x, faces[3 * f + 1]),
                                      at(x, faces[3 * f + 2]));
  return area;
}

double worst_quality(const std::vector<std::uint32_t>& faces, const std::vector<double>& x) {
  double worst = 1;
  for (std::size_t f = 0; f < faces.size() / 3; ++f)
    worst = std::min(worst, multires::triangle_quality(at(x, faces[3 * f]), at(x, faces[3 * f + 1]),
                                                       at(x, faces[3 * f + 2])));
  return worst;
}

}  // namespace

TEST_CASE("a face quadric measures area times squared distance to the face's plane", "[decimate]") {
  const double3 a{0, 0, 1}, b{2, 0, 1}, c{0, 3, 1};
  double q[SS_QUADRIC_SIZE] = {0};
  element::ss_quadric_add_triangle(a, b, c, q);
  CHECK(element::ss_quadric_error(q, a) == Approx(0).margin(1e-15));
  CHECK(element::ss_quadric_error(q, double3{5, -7, 1}) == Approx(0).margin(1e-12));
  CHECK(element::ss_quadric_error(q, double3{1, 1, 3}) == Approx(3.0 * 4.0));
  double boundary[SS_QUADRIC_SIZE] = {0};
  element::ss_quadric_add_boundary_side(a, b, c, 10.0, boundary);
  // The plane through a and b perpendicular to the face is y = 0; weight 10 |b - a|^2 = 40.
  CHECK(element::ss_quadric_error(boundary, double3{1, 0, 5}) == Approx(0).margin(1e-12));
  CHECK(element::ss_quadric_error(boundary, double3{1, 0.5, 5}) == Approx(40.0 * 0.25));
}

TEST_CASE("vertex quadrics: the OpenCL kernel and the CPU path give the same bits",
          "[decimate][opencl]") {
  opencl::Runtime& runtime = opencl::Runtime::instance();
  if (!runtime.uses_opencl()) {
    WARN("no OpenCL device: only the CPU path was tested");
    return;
  }
  std::mt19937 rng(5);
  const test::TestMesh grid = test::bumpy_grid(7, 6);  // open: boundary quadrics too
  const std::vector<std::vector<double>> poses = {grid.positions,
                                                  test::perturbed(grid.positions, 0.01, rng)};
  const mesh::Topology topology = grid.topology();
  const std::vector<double> cpu = multires::vertex_quadrics(topology, poses, 10.0, runtime, false);
  const std::vector<double> gpu = multires::vertex_quadrics(topology, poses, 10.0, runtime, true);
  REQUIRE(cpu.size() == gpu.size());
  CHECK(cpu == gpu);
}

TEST_CASE("decimated shells share one connectivity, keep the count asked for and are unflipped",
          "[decimate]") {
  const test::TestMesh sphere = test::sphere(8);  // 258 vertices
  const std::vector<std::vector<double>> poses = sphere_poses(sphere.positions);
  const multires::Decimation coarse = decimate(sphere, poses, 60);
  REQUIRE(coarse.kept.size() == 60);
  CHECK(std::is_sorted(coarse.kept.begin(), coarse.kept.end()));
  // One valid closed manifold connectivity of genus 0.
  const mesh::Topology topology = mesh::build_topology(60, coarse.faces, "coarse");
  CHECK(60 - std::int64_t(topology.edge_count()) + std::int64_t(topology.face_count()) == 2);
  for (const std::vector<double>& pose : poses) {
    const std::vector<double> x = multires::restrict_positions(pose, coarse.kept);
    for (std::size_t c = 0; c < coarse.kept.size(); ++c)
      for (int a = 0; a < 3; ++a) CHECK(x[3 * c + a] == pose[3 * coarse.kept[c] + a]);
    // Every shell is star-shaped about the origin: outward normals are unflipped ones.
    for (std::size_t f = 0; f < topology.face_count(); ++f) {
      const double3 p = at(x, coarse.faces[3 * f]), q = at(x, coarse.faces[3 * f + 1]),
                    r = at(x, coarse.faces[3 * f + 2]);
      CHECK(element::dot(element::cross(q - p, r - p), p + q + r) > 0);
    }
    CHECK(worst_quality(coarse.faces, x) >= std::min(0.3, worst_quality(sphere.faces, pose)));
  }
}

TEST_CASE("a planar patch stays planar and keeps its outline", "[decimate]") {
  test::TestMesh grid = test::bumpy_grid(10, 10);
  for (std::size_t v = 0; v < grid.positions.size() / 3; ++v) grid.positions[3 * v + 2] = 0;
  std::mt19937 rng(2);
  std::vector<double> sheared = grid.positions;
  for (std::size_t v = 0; v < sheared.size() / 3; ++v) sheared[3 * v] += 0.5 * sheared[3 * v + 1];
  const std::vector<std::vector<double>> poses = {grid.positions, sheared,
                                                  test::random_rigid_motion(grid.positions, rng)};
  const multires::Decimation coarse = decimate(grid, poses, 20);
  REQUIRE(coarse.kept.size() == 20);
  for (const std::vector<double>& pose : poses) {
    const std::vector<double> x = multires::restrict_positions(pose, coarse.kept);
    // The plane's normal in this pose, from the first fine face.
    const double3 n0 =
        element::normalize(element::cross(at(pose, grid.faces[1]) - at(pose, grid.faces[0]),
                                          at(pose, grid.faces[2]) - at(pose, grid.faces[0])));
    for (std::size_t f = 0; f < coarse.faces.size() / 3; ++f) {
      const double3 p = at(x, coarse.faces[3 * f]);
      const double3 n = element::normalize(
          element::cross(at(x, coarse.faces[3 * f + 1]) - p, at(x, coarse.faces[3 * f + 2]) - p));
      CHECK(element::dot(n, n0) == Approx(1.0).epsilon(1e-12));
    }
    CHECK(total_area(coarse.faces, x) == Approx(total_area(grid.faces, pose)).epsilon(1e-12));
  }
  for (const std::uint32_t corner : {0u, 10u, 110u, 120u})
    CHECK(std::binary_search(coarse.kept.begin(), coarse.kept.end(), corner));
}

TEST_CASE("boundary vertices stay on the boundary, fixed vertices stay fixed", "[decimate]") {
  const mesh::KeyframeSet bar = mesh::bar_keyframes(12, 15, 1.0);
  const test::TestMesh tube{bar.poses[1], bar.faces};
  const mesh::Topology fine = tube.topology();
  std::vector<char> fine_boundary(fine.vertex_count, 0);
  for (std::size_t e = 0; e < fine.edge_count(); ++e)
    if (fine.is_boundary_edge(e))
      fine_boundary[fine.edge_vertices[2 * e]] = fine_boundary[fine.edge_vertices[2 * e + 1]] = 1;

  SECTION("fixed vertices may collapse into fixed neighbours") {
    const multires::Decimation coarse = decimate(tube, bar.poses, 40, bar.fixed);
    REQUIRE(coarse.kept.size() == 40);
    const mesh::Topology topology = mesh::build_topology(40, coarse.faces, "coarse");
    std::vector<char> boundary(40, 0);
    for (std::size_t e = 0; e < topology.edge_count(); ++e)
      if (topology.is_boundary_edge(e))
        boundary[topology.edge_vertices[2 * e]] = boundary[topology.edge_vertices[2 * e + 1]] = 1;
    for (std::size_t c = 0; c < 40; ++c)
      CHECK(bool(boundary[c]) == bool(fine_boundary[coarse.kept[c]]));
    REQUIRE(!coarse.fixed.empty());
    for (const std::uint32_t c : coarse.fixed)
      CHECK(std::binary_search(bar.fixed.begin(), bar.fixed.end(), coarse.kept[c]));
  }
  SECTION("--keep-fixed keeps every fixed vertex") {
    const multires::Decimation coarse = decimate(tube, bar.poses, 40, bar.fixed, true);
    REQUIRE(coarse.fixed.size() == bar.fixed.size());
    for (std::size_t i = 0; i < bar.fixed.size(); ++i)
      CHECK(coarse.kept[coarse.fixed[i]] == bar.fixed[i]);
  }
}

TEST_CASE("decimation is deterministic and independent of the thread count", "[decimate]") {
  const mesh::KeyframeSet ellipsoids = mesh::ellipsoid_keyframes(9);
  const test::TestMesh mesh{ellipsoids.poses[0], ellipsoids.faces};
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const multires::Decimation one = decimate(mesh, ellipsoids.poses, 50);
  omp_set_num_threads(2);
  const multires::Decimation two = decimate(mesh, ellipsoids.poses, 50);
  omp_set_num_threads(threads);
  CHECK(one.kept == two.kept);
  CHECK(one.faces == two.faces);
  CHECK(one.collapses == two.collapses);
}

TEST_CASE("decimation stops where no collapse is legal", "[decimate]") {
  const test::TestMesh tetrahedron = test::tetrahedron();
  const multires::Decimation coarse = decimate(tetrahedron, {tetrahedron.positions}, 1);
  CHECK(coarse.kept.size() == 4);
  CHECK(coarse.collapses == 0);
}

TEST_CASE("hierarchy lines round-trip and reject what does not fit", "[decimate][hierarchy]") {
  multires::Hierarchy hierarchy;
  hierarchy.fine_vertex_count = 200000;
  hierarchy.fine_connectivity = 0x0123456789abcdefull;
  hierarchy.coarse_connectivity = 0xfedcba9876543210ull;
  hierarchy.kept = {0, 1, 2, 31, 32, 33, 1000, 1031, 65536, 199999};
  const std::string line = multires::hierarchy_line(hierarchy);
  CHECK(multires::is_hierarchy_line(line));
  const multires::Hierarchy parsed = multires::parse_hierarchy_line(line, "test");
  CHECK(parsed.fine_vertex_count == hierarchy.fine_vertex_count);
  CHECK(parsed.fine_connectivity == hierarchy.fine_connectivity);
  CHECK(parsed.coarse_connectivity == hierarchy.coarse_connectivity);
  CHECK(parsed.kept == hierarchy.kept);

  const auto replaced = [&](const std::string& from, const std::string& to) {
    std::string changed = line;
    changed.replace(changed.find(from), from.size(), to);
    return changed;
  };
  CHECK_THROWS_AS(
      multires::parse_hierarchy_line(replaced("coarse-vertices 10", "coarse-vertices 11"), "t"),
      Error);
  CHECK_THROWS_AS(
      multires::parse_hierarchy_line(replaced("fine-vertices 200000", "fine-vertices 199999"), "t"),
      Error);
  CHECK_THROWS_AS(multires::parse_hierarchy_line(replaced(" kept ", " kept *"), "t"), Error);
  CHECK_THROWS_AS(multires::parse_hierarchy_line(replaced("0123456789abcdef", "0123"), "t"), Error);
  CHECK_THROWS_AS(multires::parse_hierarchy_line("hierarchy fine-vertices 3", "t"), Error);

  const std::vector<std::uint32_t> faces = {0, 1, 2};
  hierarchy.fine_vertex_count = 3;
  hierarchy.fine_connectivity = multires::connectivity_checksum(faces);
  hierarchy.coarse_connectivity = multires::connectivity_checksum(faces);
  hierarchy.kept = {0, 1, 2};
  CHECK_NOTHROW(multires::check_hierarchy(hierarchy, 3, faces, 3, faces, "t"));
  CHECK_THROWS_AS(multires::check_hierarchy(hierarchy, 3, {0, 2, 1}, 3, faces, "t"), Error);
  CHECK_THROWS_AS(multires::check_hierarchy(hierarchy, 3, faces, 3, {1, 2, 0}, "t"), Error);
}

TEST_CASE("the last hierarchy line belongs to the latest decimation", "[decimate][hierarchy]") {
  const std::vector<std::string> metadata = {"hierarchy first", "note x", "hierarchy second",
                                             "other"};
  CHECK(multires::last_hierarchy_line(metadata) == std::optional<std::size_t>(2));
  CHECK(!multires::last_hierarchy_line({"note hierarchy"}));
}
