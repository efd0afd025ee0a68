#include "io/mesh_import.h"

#include <algorithm>
#include <cctype>
#include <system_error>

#include "core/topology.h"

namespace lucent {

namespace {

// Calibrated by measurement (README, "Memory"): the peak resident size of `lucent info` on
// generated binary PLY meshes of 2 x 10^5 to 10^7 triangles, and on GLB files, with a margin.
constexpr uint64_t kImportBaseBytes = 160ull << 20;
constexpr uint64_t kImportBytesPerTriangle = 480;
constexpr uint64_t kGltfBytesPerFileByte = 6;
std::string lower_extension(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}
}  // namespace

uint64_t import_memory_estimate(uint64_t triangles) { return kImportBaseBytes + kImportBytesPerTriangle * triangles; }
uint64_t gltf_memory_estimate(uint64_t file_bytes) { return kImportBaseBytes + kGltfBytesPerFileByte * file_bytes; }

Result<ImportedMesh> import_mesh(const std::filesystem::path& path, const ImportOptions& options) {
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Error::bad_input(name + ": no such file");
  if (std::filesystem::is_directory(path, ec)) return Error::bad_input(name + ": is a folder, not a mesh file");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return Error::bad_input(name + ": cannot read (" + ec.message() + ")");
  if (size == 0) return Error::bad_input(name + ": the file is empty");

  const std::string ext = lower_extension(path);
  Result<ImportedMesh> read = Error::bad_input("");
  if (ext == ".gltf" || ext == ".glb") {
    read = read_gltf(path);
  } else if (ext == ".ply" || ext == ".obj" || ext == ".stl") {
    read = read_with_assimp(path);
  } else {
    return Error::bad_input(name + ": unknown mesh format '" + ext +
                            "' (Lucent reads .gltf, .glb, .ply, .obj and .stl)");
  }
  if (!read) return read.error();
  ImportedMesh out = std::move(read).value();

  out.report.topology_options.weld_positions = out.report.format == "glTF";
  if (Status s = validate_mesh(out.mesh, name); !s) return s.error();
  if (options.analyze_file_topology) out.report.file_topology = analyze_topology(out.mesh, out.report.topology_options);
  Result<SanitizeReport> clean = clean_mesh(out.mesh, name);
  if (!clean) return clean.error();
  out.report.degenerate_dropped = clean->degenerate_triangles;
  out.report.unused_dropped = clean->unused_vertices;
  // Assimp rebuilds OBJ and PLY vertices from the faces, so vertices no face uses never reach
  // the reader; the file's own count tells how many there were.
  if (out.report.vertices_in_file && *out.report.vertices_in_file > out.mesh.vertex_count() + clean->unused_vertices)
    out.report.unused_dropped = *out.report.vertices_in_file - out.mesh.vertex_count();
  if (clean->degenerate_triangles)
    out.report.notes.push_back("dropped " + std::to_string(clean->degenerate_triangles) +
                               " degenerate triangles (zero area or a repeated vertex)");
  if (out.report.unused_dropped)
    out.report.notes.push_back("dropped " + std::to_string(out.report.unused_dropped) +
                               " vertices that no triangle uses");
  if (clean->zero_normals_replaced)
    out.report.notes.push_back("replaced " + std::to_string(clean->zero_normals_replaced) +
                               " zero-length normals with face normals");
  if (out.report.skipped_primitives)
    out.report.notes.push_back("skipped " + std::to_string(out.report.skipped_primitives) +
                               " point or line primitives");

  out.report.normals_from_file = out.mesh.has_normals();
  if (options.flip_inward) {
    const Topology topo = analyze_topology(out.mesh, out.report.topology_options);
    if (topo.inward()) {
      flip_winding(out.mesh);
      out.report.flipped = true;
      out.report.notes.push_back("faces were wound inward (signed volume < 0): flipped");
    }
  }
  if (!out.mesh.has_normals() && options.generate_normals) {
    compute_smooth_normals(out.mesh);
    out.report.normals_generated = true;
  }
  return out;
}

}  // namespace lucent
