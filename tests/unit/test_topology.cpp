// Mesh topology: the canonical edge order and bending stencils of docs/frame-stack.md, and the
// rejection of meshes that are not consistently oriented 2-manifolds.

#include <catch2/catch.hpp>

#include <functional>
#include <set>

#include "common/error.h"
#include "fixtures.h"
#include "mesh/topology.h"

using namespace shellspline;
using Catch::Matchers::Contains;

namespace {

/// The message of the bad-input Error that `check` throws, or "" when it throws none.
std::string bad_input_message(const std::function<void()>& check) {
  try {
    check();
  } catch (const Error& error) {
    CHECK(error.code() == ExitCode::bad_input);
    return error.what();
  }
  return "";
}

std::string topology_error(std::size_t vertex_count, std::vector<std::uint32_t> faces) {
  return bad_input_message(
      [&] { mesh::build_topology(vertex_count, std::move(faces), "mesh.obj"); });
}

/// True when (a, b, c) is face f up to a cyclic shift (same orientation).
bool is_face(const std::vector<std::uint32_t>& faces, std::size_t f, std::uint32_t a,
             std::uint32_t b, std::uint32_t c) {
  const std::uint32_t* x = &faces[3 * f];
  for (int s = 0; s < 3; ++s)
    if (x[s] == a && x[(s + 1) % 3] == b && x[(s + 2) % 3] == c) return true;
  return false;
}

}  // namespace

TEST_CASE("edges are numbered by first appearance and oriented as in their first face",
          "[topology]") {
  // Two triangles of a square: (0 1 2) and (0 2 3) share the diagonal 0-2.
  const mesh::Topology t = mesh::build_topology(4, {0, 1, 2, 0, 2, 3}, "square");
  REQUIRE(t.edge_count() == 5);
  CHECK(t.edge_vertices == std::vector<std::uint32_t>{0, 1, 1, 2, 2, 0, 2, 3, 3, 0});
  CHECK(t.face_edges == std::vector<std::uint32_t>{0, 1, 2, 2, 3, 4});
  CHECK(t.edge_faces == std::vector<std::uint32_t>{0, mesh::no_index, 0, mesh::no_index, 0, 1, 1,
                                                   mesh::no_index, 1, mesh::no_index});
  // The diagonal: i -> j = 2 -> 0 as in face 0, k = 1 opposite in face 0, l = 3 in face 1.
  CHECK(
      std::vector<std::uint32_t>(t.bending_stencils.begin() + 8, t.bending_stencils.begin() + 12) ==
      std::vector<std::uint32_t>{2, 0, 1, 3});
  CHECK(t.bending_stencils[3] == mesh::no_index);
  CHECK(t.interior_edge_count() == 1);
  CHECK(t.is_boundary_edge(0));
  CHECK_FALSE(t.is_boundary_edge(2));
}

TEST_CASE("stencils and face edges agree with the faces on closed and open meshes", "[topology]") {
  for (const test::TestMesh& m : {test::tetrahedron(), test::cube(), test::sphere(4),
                                  test::flat_strip(5), test::bumpy_grid(4, 3)}) {
    const mesh::Topology t = m.topology();
    const std::size_t vertex_count = m.positions.size() / 3;
    // Euler: V - E + F = 2 for the closed meshes here (spheres), 1 for the discs.
    const auto euler = static_cast<long>(vertex_count) - static_cast<long>(t.edge_count()) +
                       static_cast<long>(t.face_count());
    const bool closed = t.interior_edge_count() == t.edge_count();
    CHECK(euler == (closed ? 2 : 1));
    std::set<std::pair<std::uint32_t, std::uint32_t>> seen;
    for (std::size_t e = 0; e < t.edge_count(); ++e) {
      const std::uint32_t* s = &t.bending_stencils[4 * e];
      const std::uint32_t f1 = t.edge_faces[2 * e], f2 = t.edge_faces[2 * e + 1];
      CHECK(s[0] == t.edge_vertices[2 * e]);
      CHECK(s[1] == t.edge_vertices[2 * e + 1]);
      CHECK(is_face(t.faces, f1, s[0], s[1], s[2]));
      if (f2 == mesh::no_index) {
        CHECK(s[3] == mesh::no_index);
      } else {
        CHECK(f2 > f1);  // f1 is the first face with the edge
        CHECK(is_face(t.faces, f2, s[1], s[0], s[3]));
      }
      CHECK(seen.insert({std::min(s[0], s[1]), std::max(s[0], s[1])}).second);  // no duplicates
    }
    // Scanning the sides in order meets every edge number first in increasing order.
    std::uint32_t next_new_edge = 0;
    for (std::size_t f = 0; f < t.face_count(); ++f)
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t e = t.face_edges[3 * f + c];
        const std::uint32_t a = t.faces[3 * f + c], b = t.faces[3 * f + (c + 1) % 3];
        const std::set<std::uint32_t> side{a, b};
        CHECK(side == std::set<std::uint32_t>{t.edge_vertices[2 * e], t.edge_vertices[2 * e + 1]});
        CHECK(e <= next_new_edge);
        if (e == next_new_edge) ++next_new_edge;
      }
    CHECK(next_new_edge == t.edge_count());
  }
  CHECK(test::flat_strip(5).topology().interior_edge_count() == 5 + 4);
}

TEST_CASE("topology rejects meshes that are not oriented manifolds, naming the face",
          "[topology][reject]") {
  CHECK(topology_error(4, {0, 1, 2, 0, 2, 3}).empty());
  CHECK_THAT(topology_error(4, {0, 1, 2, 1, 0, 3, 0, 1, 3}),
             Contains("mesh.obj") && Contains("face 2 makes an edge non-manifold"));
  CHECK_THAT(topology_error(4, {0, 1, 2, 0, 3, 2}),
             Contains("face 1 is oriented inconsistently with face 0"));
  // Bowtie: two triangles touching at vertex 0 only.
  CHECK_THAT(topology_error(5, {0, 1, 2, 0, 3, 4}),
             Contains("vertex 0 is non-manifold: its faces do not form one fan"));
  // Two closed tetrahedra sharing one vertex: each fan is closed, still two fans.
  CHECK_THAT(topology_error(7, {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2,  //
                                0, 4, 5, 0, 6, 4, 0, 5, 6, 4, 6, 5}),
             Contains("vertex 0 is non-manifold"));
  CHECK_THAT(topology_error(5, {0, 1, 2, 0, 2, 3}), Contains("vertex 4 is in no face"));
  CHECK_THAT(topology_error(7, {0, 1, 2}), Contains("7 vertices cannot all be in 1 faces"));
  CHECK_THAT(topology_error(4, {0, 1, 2, 0, 2, 2}),
             Contains("face 1 is degenerate: it repeats a vertex"));
  CHECK_THAT(topology_error(3, {0, 1, 2, 0, 2, 3}),
             Contains("face 1 has vertex index 3 but the mesh has 3 vertices"));
  CHECK_THAT(topology_error(3, {0, 1}), Contains("not a multiple of 3"));
}

TEST_CASE("meshes that share their faces pass; the first difference is named",
          "[topology][reject]") {
  const std::vector<std::uint32_t> square = {0, 1, 2, 0, 2, 3};
  const auto same_faces_error = [&](const std::vector<std::uint32_t>& faces) {
    return bad_input_message([&] { mesh::require_same_faces(faces, "b.obj", square, "a.obj"); });
  };
  CHECK(same_faces_error(square).empty());
  CHECK_THAT(same_faces_error({0, 1, 2, 0, 3, 2}),
             Contains("b.obj") && Contains("face 1 is (0 3 2) but in a.obj it is (0 2 3)"));
  CHECK_THAT(same_faces_error({0, 1, 2}), Contains("b.obj: has 1 faces but a.obj has 2"));
  CHECK_THAT(same_faces_error({0, 1, 2, 0, 2, 3, 1, 3, 2}),
             Contains("has 3 faces but a.obj has 2"));
}
