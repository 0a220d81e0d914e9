// Mesh files: exact round trips through OBJ, OFF and PLY, STL through OpenMesh (float32), the
// variants of each format that readers meet, and the rejections.

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>

#include "common/error.h"
#include "fixtures.h"
#include "mesh/mesh_io.h"
#include "mesh/topology.h"
#include "stack_helpers.h"

using namespace shellspline;
using Catch::Matchers::Contains;

namespace {

std::string read_error(const std::string& path) {
  try {
    mesh::read_mesh(path);
  } catch (const Error& error) {
    CHECK(error.code() == ExitCode::bad_input);
    return error.what();
  }
  return "";
}

/// A curved grid with coordinates that need all 17 digits, tiny and negative-zero values.
test::TestMesh awkward_mesh() {
  test::TestMesh m = test::bumpy_grid(5, 4);
  std::mt19937 rng(5);
  m.positions = test::perturbed(m.positions, 1.0 / 3.0, rng);
  m.positions[0] = 1e-300;
  m.positions[1] = -0.0;
  m.positions[2] = 123456789.123456789;
  m.positions[4] = std::nextafter(1.0, 2.0);
  return m;
}

double total_area(const std::vector<double>& x, const std::vector<std::uint32_t>& faces) {
  double area = 0;
  for (std::size_t f = 0; f < faces.size(); f += 3) {
    const double* a = &x[3 * faces[f]];
    const double* b = &x[3 * faces[f + 1]];
    const double* c = &x[3 * faces[f + 2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    area += 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  }
  return area;
}

}  // namespace

TEST_CASE("OBJ, OFF and PLY round-trip positions bit for bit", "[mesh_io]") {
  test::TemporaryFolder folder;
  const test::TestMesh m = awkward_mesh();
  for (const std::string extension : {"obj", "off", "ply", "PLY"}) {
    INFO(extension);
    const std::string path = folder.path("mesh." + extension);
    mesh::write_mesh(path, m.positions, m.faces);
    const mesh::MeshData back = mesh::read_mesh(path);
    CHECK(back.faces == m.faces);
    REQUIRE(back.positions.size() == m.positions.size());
    CHECK(std::memcmp(back.positions.data(), m.positions.data(),
                      m.positions.size() * sizeof(double)) == 0);  // -0.0 too
  }
}

TEST_CASE("STL goes through OpenMesh: float32 coordinates, vertices merged", "[mesh_io]") {
  test::TemporaryFolder folder;
  const test::TestMesh m = test::sphere(4);
  mesh::write_mesh(folder.path("mesh.stl"), m.positions, m.faces);
  const mesh::MeshData back = mesh::read_mesh(folder.path("mesh.stl"));
  CHECK(back.positions.size() == m.positions.size());
  CHECK(back.faces.size() == m.faces.size());
  CHECK_NOTHROW(mesh::build_topology(back.positions.size() / 3, back.faces, "stl"));
  CHECK(total_area(back.positions, back.faces) ==
        Approx(total_area(m.positions, m.faces)).epsilon(1e-6));
}

TEST_CASE("readers accept the usual variants of OBJ, OFF and PLY", "[mesh_io]") {
  test::TemporaryFolder folder;
  const std::vector<double> expected = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::vector<std::uint32_t> faces = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};

  test::write_bytes(folder.path("a.obj"),
                    "# comment\r\nmtllib x.mtl\r\no thing\r\nv 0 0 0 1.0\r\nv 1 0 0 0.5 0.5 0.5\r\n"
                    "vn 0 0 1\r\nvt 0 0\r\nv 0 1 0\r\nv 0 0 1\r\ng group\r\ns off\r\n"
                    "f 1 3 2\r\nf 1/1 2/1 4/1\r\nf 1//1 4//1 3//1\r\nf -3/1/1 -2/1/1 -1/1/1\r\n");
  mesh::MeshData m = mesh::read_mesh(folder.path("a.obj"));
  CHECK(m.positions == expected);
  CHECK(m.faces == faces);

  test::write_bytes(
      folder.path("a.off"),
      "COFF\n# vertices with colours\n4 4 6\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n"
      "0 1 0 0 0 255 255\n\n0 0 1 9 9 9 9\n3 0 2 1\n3 0 1 3 200 0 0\n3 0 3 2\n3 1 2 3\n");
  m = mesh::read_mesh(folder.path("a.off"));
  CHECK(m.positions == expected);
  CHECK(m.faces == faces);
  test::write_bytes(folder.path("b.off"),
                    "OFF 4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                    "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  CHECK(mesh::read_mesh(folder.path("b.off")).faces == faces);

  test::write_bytes(folder.path("a.ply"),
                    "ply\nformat ascii 1.0\ncomment made by hand\nobj_info none\nelement vertex 4\n"
                    "property float x\nproperty float y\nproperty float z\nproperty uchar red\n"
                    "element face 4\nproperty list uchar int vertex_indices\nproperty int flags\n"
                    "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
                    "0 0 0 1\n1 0 0 2\n0 1 0 3\n0 0 1 4\n3 0 2 1 0\n3 0 1 3 0\n3 0 3 2 0\n"
                    "3 1 2 3 0\n0 1\n");
  m = mesh::read_mesh(folder.path("a.ply"));
  CHECK(m.positions == expected);
  CHECK(m.faces == faces);

  // Binary big-endian with doubles, a normal and an int16 list count.
  std::string big =
      "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty double x\n"
      "property double y\nproperty double z\nproperty float nx\nelement face 4\n"
      "property list short uint vertex_index\nend_header\n";
  const auto put_big = [&](const void* data, std::size_t size) {
    const auto* bytes = static_cast<const char*>(data);
    for (std::size_t b = size; b-- > 0;) big += bytes[b];
  };
  for (std::size_t v = 0; v < 4; ++v) {
    for (int c = 0; c < 3; ++c) put_big(&expected[3 * v + c], 8);
    const float normal = 0.5f;
    put_big(&normal, 4);
  }
  for (std::size_t f = 0; f < 4; ++f) {
    const std::int16_t three = 3;
    put_big(&three, 2);
    for (int c = 0; c < 3; ++c) put_big(&faces[3 * f + c], 4);
  }
  test::write_bytes(folder.path("big.ply"), big);
  m = mesh::read_mesh(folder.path("big.ply"));
  CHECK(m.positions == expected);
  CHECK(m.faces == faces);
  test::write_bytes(folder.path("cut.ply"), big.substr(0, big.size() - 3));
  CHECK_THAT(read_error(folder.path("cut.ply")), Contains("truncated"));
  test::write_bytes(folder.path("long.ply"), big + "xx");
  CHECK_THAT(read_error(folder.path("long.ply")), Contains("bytes after the last PLY element"));
}

TEST_CASE("mesh readers reject what is not a triangle mesh, naming file and line",
          "[mesh_io][reject]") {
  test::TemporaryFolder folder;
  const auto error_of = [&](const std::string& name, const std::string& content) {
    test::write_bytes(folder.path(name), content);
    return read_error(folder.path(name));
  };
  CHECK_THAT(error_of("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"),
             Contains("quad.obj: line 5: face with 4 vertices: only triangles"));
  CHECK_THAT(error_of("ahead.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 1 1 0\n"),
             Contains("line 3: face refers to vertex 3"));
  CHECK_THAT(error_of("zero.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n"),
             Contains("face refers to vertex 0"));
  CHECK_THAT(error_of("nan.obj", "v 0 0 0\nv nan 0 0\nv 1 1 0\nf 1 2 3\n"),
             Contains("nan.obj: vertex 1 has a coordinate that is not finite"));
  CHECK_THAT(error_of("inf.obj", "v 0 0 0\nv 1 0 0\nv 1 1e999 0\nf 1 2 3\n"),
             Contains("line 3") && Contains("is not a number"));
  CHECK_THAT(error_of("text.obj", "v 0 zero 0\n"), Contains("line 1: 'zero' is not a number"));
  CHECK_THAT(error_of("short.obj", "v 0 0\n"), Contains("a vertex needs three coordinates"));
  CHECK_THAT(error_of("empty.obj", "v 0 0 0\n"), Contains("the mesh has no faces"));
  CHECK_THAT(error_of("quad.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"),
             Contains("face with 4 vertices"));
  CHECK_THAT(error_of("big.off", "OFF\n1000000000 1 0\n0 0 0\n"), Contains("counts do not fit"));
  CHECK_THAT(error_of("cut.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n"), Contains("truncated"));
  CHECK_THAT(error_of("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
             Contains("vertex index 3 is out of range"));
  CHECK_THAT(error_of("no.off", "PLY\n"), Contains("not an OFF file"));
  CHECK_THAT(error_of("quad.ply",
                      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                      "property float y\nproperty float z\nelement face 1\n"
                      "property list uchar int vertex_indices\nend_header\n"
                      "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"),
             Contains("face 0 has 4 vertices"));
  CHECK_THAT(error_of("huge.ply",
                      "ply\nformat binary_little_endian 1.0\nelement vertex "
                      "4000000000\nproperty float x\nproperty float y\n"
                      "property float z\nend_header\n"),
             Contains("4000000000 entries do not fit the file"));
  CHECK_THAT(error_of("noxyz.ply",
                      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float u\n"
                      "end_header\n0\n"),
             Contains("no x, y and z"));
  CHECK_THAT(error_of("nohead.ply", "ply\nformat ascii 1.0\n"), Contains("no 'end_header'"));
  CHECK_THAT(error_of("weird.ply",
                      "ply\nformat ascii 1.0\nelement vertex 1\n"
                      "property quaternion q\nend_header\n"),
             Contains("line 4: malformed property"));
  try {
    mesh::read_mesh(folder.path("missing.obj"));
    FAIL("read a missing file");
  } catch (const Error& error) {
    CHECK(error.code() == ExitCode::other);
    CHECK_THAT(error.what(), Contains("missing.obj: cannot open"));
  }
  try {
    mesh::read_mesh(folder.path("mesh.vrml"));
    FAIL("read an unknown format");
  } catch (const Error& error) {
    CHECK(error.code() == ExitCode::usage);
  }
}

TEST_CASE("fixed-vertex lists: comments, sorting, range", "[mesh_io]") {
  test::TemporaryFolder folder;
  test::write_bytes(folder.path("mask.txt"), "# bottom ring\n5 3\n3 # again\n\n0\n");
  CHECK(mesh::read_index_list(folder.path("mask.txt"), 6) == std::vector<std::uint32_t>{0, 3, 5});
  try {
    mesh::read_index_list(folder.path("mask.txt"), 5);
    FAIL("accepted vertex 5 of 5");
  } catch (const Error& error) {
    CHECK_THAT(error.what(), Contains("mask.txt: line 2: vertex 5 is out of range"));
  }
  test::write_bytes(folder.path("bad.txt"), "1 -2\n");
  CHECK_THROWS_WITH(mesh::read_index_list(folder.path("bad.txt"), 5),
                    Contains("'-2' is not a vertex index"));
}

TEST_CASE("the PLY reader agrees with OpenMesh on the shared data", "[mesh_io][data]") {
  const char* shared = std::getenv("SHELLSPLINE_SHARED_DATA");
  const std::string path =
      std::string(shared && *shared ? shared : SHELLSPLINE_SHARED_DATA) + "/cactus/cactus0.ply";
  if (!std::ifstream(path).good()) {
    WARN("shared data absent (" << path << "): skipped");
    return;
  }
  const mesh::MeshData ours = mesh::read_mesh(path);
  OpenMesh::TriMesh_ArrayKernelT<> reference;
  REQUIRE(OpenMesh::IO::read_mesh(reference, path));
  REQUIRE(ours.positions.size() == 3 * reference.n_vertices());
  REQUIRE(ours.faces.size() == 3 * reference.n_faces());
  CHECK(ours.positions.size() == 3 * 5261);
  // The file is ASCII PLY declaring float properties: OpenMesh rounds the decimals to float32,
  // we keep them to double precision.
  std::size_t far = 0;
  for (const auto vertex : reference.vertices())
    for (int c = 0; c < 3; ++c) {
      const double value = ours.positions[3 * static_cast<std::size_t>(vertex.idx()) + c];
      const double reference_value = static_cast<double>(reference.point(vertex)[c]);
      far += std::abs(value - reference_value) <= 1e-7 * std::abs(reference_value) ? 0 : 1;
    }
  CHECK(far == 0);
  // OpenMesh may start a face's vertex cycle at another corner: compare up to rotation.
  std::size_t f = 0, mismatches = 0;
  for (const auto face : reference.faces()) {
    std::vector<std::uint32_t> corners;
    for (const auto vertex : face.vertices())
      corners.push_back(static_cast<std::uint32_t>(vertex.idx()));
    bool same = false;
    for (int shift = 0; shift < 3; ++shift)
      same = same || (corners[0] == ours.faces[3 * f + shift] &&
                      corners[1] == ours.faces[3 * f + (shift + 1) % 3] &&
                      corners[2] == ours.faces[3 * f + (shift + 2) % 3]);
    mismatches += same ? 0 : 1;
    ++f;
  }
  CHECK(mismatches == 0);
}
