#include "mesh/mesh_io.h"

#include <OpenMesh/Core/IO/IOManager.hh>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/IO/importer/ImporterT.hh>
#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <fstream>
#include <sstream>

#include "common/byte_stream.h"
#include "common/error.h"
#include "common/output_file.h"
#include "mesh/mesh_formats.h"

namespace shellspline::mesh {
namespace {

struct DoubleTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using PolyMesh = OpenMesh::PolyMesh_ArrayKernelT<DoubleTraits>;
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

/// Records vertices and faces exactly as the reader delivers them, before OpenMesh's
/// half-edge structure drops or duplicates anything (ImporterT duplicates the vertices of a
/// non-manifold face), so that our own validation can name the offending face.
class RecordingImporter : public OpenMesh::IO::ImporterT<PolyMesh> {
 public:
  RecordingImporter(PolyMesh& mesh, std::vector<int>& vertex_handles,
                    std::vector<std::uint32_t>& faces, bool& polygon_seen)
      : ImporterT<PolyMesh>(mesh),
        vertex_handles_(vertex_handles),
        faces_(faces),
        polygon_seen_(polygon_seen) {}

  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3f& point) override {
    return record(ImporterT<PolyMesh>::add_vertex(point));
  }
  OpenMesh::VertexHandle add_vertex(const OpenMesh::Vec3d& point) override {
    return record(ImporterT<PolyMesh>::add_vertex(point));
  }
  OpenMesh::VertexHandle add_vertex() override { return record(ImporterT<PolyMesh>::add_vertex()); }
  OpenMesh::FaceHandle add_face(const VHandles& indices) override {
    if (indices.size() != 3) {
      polygon_seen_ = true;
    } else {
      for (const OpenMesh::VertexHandle& vertex : indices)
        faces_.push_back(static_cast<std::uint32_t>(vertex.idx()));
    }
    return ImporterT<PolyMesh>::add_face(indices);
  }

 private:
  OpenMesh::VertexHandle record(OpenMesh::VertexHandle vertex) {
    vertex_handles_.push_back(vertex.idx());
    return vertex;
  }

  std::vector<int>& vertex_handles_;
  std::vector<std::uint32_t>& faces_;
  bool& polygon_seen_;
};

/// Keeps OpenMesh's own complaints off stderr; ours are more precise.
void silence_openmesh() {
  static const bool done = [] {
    omerr().disable();
    omlog().disable();
    omout().disable();
    return true;
  }();
  (void)done;
}

std::string lowercase_extension(const std::string& path) {
  const std::size_t dot = path.find_last_of('.');
  const std::size_t slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string extension = path.substr(dot + 1);
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

/// STL through OpenMesh: vertices merged by position, float32 coordinates.
MeshData read_stl(const std::string& path) {
  silence_openmesh();
  if (!std::ifstream(path).good()) throw_io_error(path, "cannot open");
  PolyMesh mesh;
  MeshData data;
  std::vector<int> vertex_handles;
  bool polygon_seen = false;
  RecordingImporter importer(mesh, vertex_handles, data.faces, polygon_seen);
  OpenMesh::IO::Options options;
  if (!OpenMesh::IO::IOManager().read(path, importer, options))
    throw_bad_input(path, "cannot read the mesh (malformed file)");
  if (polygon_seen) throw_bad_input(path, "the mesh has faces that are not triangles");
  if (data.faces.empty()) throw_bad_input(path, "the mesh has no faces");

  // Positions of the file's own vertices (set_point may come after add_vertex), and face
  // indices renumbered from OpenMesh handles to the file's vertex order.
  std::vector<std::uint32_t> file_index(mesh.n_vertices(), std::uint32_t(-1));
  data.positions.reserve(3 * vertex_handles.size());
  for (std::size_t i = 0; i < vertex_handles.size(); ++i) {
    const PolyMesh::Point& point = mesh.point(PolyMesh::VertexHandle(vertex_handles[i]));
    data.positions.insert(data.positions.end(), {point[0], point[1], point[2]});
    file_index[static_cast<std::size_t>(vertex_handles[i])] = static_cast<std::uint32_t>(i);
  }
  for (std::uint32_t& index : data.faces) index = file_index.at(index);
  return data;
}

void write_stl(const std::string& path, const std::vector<double>& positions,
               const std::vector<std::uint32_t>& faces) {
  silence_openmesh();
  TriMesh mesh;
  const std::size_t vertex_count = positions.size() / 3;
  for (std::size_t v = 0; v < vertex_count; ++v)
    mesh.add_vertex(TriMesh::Point(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]));
  for (std::size_t f = 0; f < faces.size(); f += 3) {
    const TriMesh::FaceHandle face =
        mesh.add_face(TriMesh::VertexHandle(static_cast<int>(faces[f])),
                      TriMesh::VertexHandle(static_cast<int>(faces[f + 1])),
                      TriMesh::VertexHandle(static_cast<int>(faces[f + 2])));
    if (!face.is_valid())
      throw_bad_input(path, "face " + std::to_string(f / 3) + " cannot be written");
  }
  if (!OpenMesh::IO::write_mesh(mesh, path, OpenMesh::IO::Options::Binary))
    throw_io_error(path, "cannot write the mesh");
}

std::string read_file(const std::string& path) {
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_io_error(path, "cannot open");
  std::string content;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size > 0) content.resize(static_cast<std::size_t>(size));
  if (!in.read(content.data(), static_cast<std::streamsize>(content.size())))
    throw_io_error(path, "read failed");
  return content;
}

}  // namespace

bool is_mesh_path(const std::string& path) {
  const std::string extension = lowercase_extension(path);
  return extension == "obj" || extension == "ply" || extension == "off" || extension == "stl";
}

MeshData read_mesh(const std::string& path) {
  if (!is_mesh_path(path))
    throw Error(ExitCode::usage, path, "unknown mesh format (use .obj, .ply, .off or .stl)");
  const std::string extension = lowercase_extension(path);
  MeshData data;
  if (extension == "stl") {
    data = read_stl(path);
  } else {
    const std::string content = read_file(path);
    data = extension == "obj"   ? read_obj(path, content)
           : extension == "off" ? read_off(path, content)
                                : read_ply(path, content);
  }
  for (std::size_t i = 0; i < data.positions.size(); ++i)
    if (!std::isfinite(data.positions[i]))
      throw_bad_input(path,
                      "vertex " + std::to_string(i / 3) + " has a coordinate that is not finite");
  return data;
}

void write_mesh(const std::string& path, const std::vector<double>& positions,
                const std::vector<std::uint32_t>& faces) {
  if (!is_mesh_path(path))
    throw Error(ExitCode::usage, path, "unknown mesh format (use .obj, .ply, .off or .stl)");
  TemporaryPath temporary(path);
  write_mesh_unstaged(temporary.path(), positions, faces);
  temporary.commit();
}

void write_mesh_unstaged(const std::string& path, const std::vector<double>& positions,
                         const std::vector<std::uint32_t>& faces) {
  if (!is_mesh_path(path))
    throw Error(ExitCode::usage, path, "unknown mesh format (use .obj, .ply, .off or .stl)");
  const std::string extension = lowercase_extension(path);
  if (extension == "stl") {
    write_stl(path, positions, faces);
    return;
  }
  const std::string content = extension == "obj"   ? obj_text(positions, faces)
                              : extension == "off" ? off_text(positions, faces)
                                                   : ply_bytes(positions, faces);
  errno = 0;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) throw_io_error(path, "cannot open for writing");
  OutputStream out(fd, path);
  try {
    out.write(content);
    out.flush();
  } catch (...) {
    ::close(fd);
    throw;
  }
  errno = 0;
  if (::close(fd) != 0) throw_io_error(path, "close failed");
}

std::vector<std::uint32_t> read_index_list(const std::string& path, std::size_t vertex_count) {
  std::ifstream in(path);
  if (!in) throw_io_error(path, "cannot open");
  std::vector<std::uint32_t> indices;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::size_t comment = line.find('#');
    std::istringstream words(line.substr(0, comment));
    std::string word;
    while (words >> word) {
      const std::string where = path + ": line " + std::to_string(line_number);
      if (word.find_first_not_of("0123456789") != std::string::npos || word.size() > 10)
        throw_bad_input(where, "'" + word + "' is not a vertex index");
      const unsigned long long index = std::stoull(word);
      if (index >= vertex_count)
        throw_bad_input(where, "vertex " + word + " is out of range (the mesh has " +
                                   std::to_string(vertex_count) + " vertices)");
      indices.push_back(static_cast<std::uint32_t>(index));
    }
  }
  std::sort(indices.begin(), indices.end());
  indices.erase(std::unique(indices.begin(), indices.end()), indices.end());
  return indices;
}

}  // namespace shellspline::mesh
