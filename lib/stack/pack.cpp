#include "stack/pack.h"

#include <cstdio>
#include <filesystem>
#include <memory>

#include "common/error.h"
#include "common/output_file.h"
#include "mesh/mesh_io.h"
#include "mesh/topology.h"
#include "mesh/validate.h"
#include "stack/frame_stack.h"

namespace shellspline::stack {
void pack(const std::vector<std::string>& mesh_paths, const PackOptions& options,
          OutputStream& output) {
  if (mesh_paths.empty()) throw Error(ExitCode::usage, "pack", "no meshes given");
  if (!options.times.empty() && options.times.size() != mesh_paths.size())
    throw Error(ExitCode::usage, "--at",
                std::to_string(options.times.size()) + " times for " +
                    std::to_string(mesh_paths.size()) + " meshes");

  // Step 1: the first mesh defines the connectivity; validate it.
  mesh::MeshData first = mesh::read_mesh(mesh_paths[0]);
  const std::size_t vertex_count = first.positions.size() / 3;
  const mesh::Topology topology = mesh::build_topology(vertex_count, first.faces, mesh_paths[0]);
  mesh::check_shell(topology, first.positions, mesh_paths[0]);

  // Step 2: the header.
  Header header;
  header.kind = Kind::positions;
  header.vertex_count = vertex_count;
  header.edge_count = topology.edge_count();
  header.faces = first.faces;
  if (!options.fixed_mask.empty())
    header.fixed = mesh::read_index_list(options.fixed_mask, vertex_count);
  for (std::size_t i = 0; i < mesh_paths.size(); ++i)
    header.frames.push_back(
        {options.times.empty() ? static_cast<std::int64_t>(i) : options.times[i],
         options.keyframes});
  try {
    validate_header(header, "--at");
  } catch (const Error& error) {
    throw Error(ExitCode::usage, "--at", error.problem());
  }

  // Step 3: stream the meshes, one frame each.
  Writer writer(output, header);
  Frame frame;
  frame.positions = std::move(first.positions);
  writer.write(frame);
  for (std::size_t i = 1; i < mesh_paths.size(); ++i) {
    mesh::MeshData next = mesh::read_mesh(mesh_paths[i]);
    if (next.positions.size() != 3 * vertex_count)
      throw_bad_input(mesh_paths[i], "has " + std::to_string(next.positions.size() / 3) +
                                         " vertices but " + mesh_paths[0] + " has " +
                                         std::to_string(vertex_count));
    mesh::require_same_faces(next.faces, mesh_paths[i], first.faces, mesh_paths[0]);
    mesh::check_shell(topology, next.positions, mesh_paths[i]);
    frame.positions = std::move(next.positions);
    writer.write(frame);
  }
  writer.finish();
}

std::string expand_frame_pattern(const std::string& pattern, std::int64_t value) {
  std::string result;
  int conversions = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (pattern[i] != '%') {
      result += pattern[i];
      continue;
    }
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      result += '%';
      ++i;
      continue;
    }
    std::size_t end = i + 1;
    while (end < pattern.size() && pattern[end] >= '0' && pattern[end] <= '9') ++end;
    if (end >= pattern.size() || pattern[end] != 'd' || end - i > 4)
      throw Error(ExitCode::usage, pattern, "only %d, %0Nd and %% conversions are allowed");
    char text[64];
    const std::string spec = pattern.substr(i, end - i) + "lld";
    std::snprintf(text, sizeof text, spec.c_str(), static_cast<long long>(value));
    result += text;
    ++conversions;
    i = end;
  }
  if (conversions != 1)
    throw Error(ExitCode::usage, pattern, "the pattern needs exactly one %d for the frame time");
  return result;
}

std::vector<std::string> unpack(const std::string& stack_path, const std::string& pattern) {
  expand_frame_pattern(pattern, 0);
  if (!mesh::is_mesh_path(pattern))
    throw Error(ExitCode::usage, pattern, "unknown mesh format (use .obj, .ply, .off or .stl)");
  Reader reader(stack_path);
  const Header& header = reader.header();

  // Step 1: every mesh to a temporary file beside its final name, one frame in memory.
  std::vector<std::unique_ptr<TemporaryPath>> staged;
  Frame frame;
  while (reader.next(frame)) {
    if (frame.positions.empty()) continue;  // lta frames without positions have no shell
    const FrameTime& time = header.frames[reader.frames_read() - 1];
    const std::string path = expand_frame_pattern(pattern, time.time);
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    std::error_code error;
    if (!folder.empty() && !std::filesystem::is_directory(folder) &&
        !std::filesystem::create_directories(folder, error))
      throw Error(ExitCode::other, folder.string(), "cannot create the folder: " + error.message());
    staged.push_back(std::make_unique<TemporaryPath>(path));
    mesh::write_mesh_unstaged(staged.back()->path(), frame.positions, header.faces);
  }

  // Step 2: the whole stack was valid; put every file in place.
  std::vector<std::string> written;
  for (const auto& file : staged) {
    file->commit();
    written.push_back(file->final_path());
  }
  return written;
}

}  // namespace shellspline::stack
