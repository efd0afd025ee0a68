// Mesh import: glTF 2.0 (.gltf, .glb) through tinygltf; PLY, OBJ and STL through Assimp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/result.h"
#include "core/topology.h"

namespace lucent {

struct ImportOptions {
  // Give meshes without normals smooth, area-weighted ones.
  bool generate_normals = true;
  // Turn an inward-wound closed mesh outward (signed volume < 0 means inward).
  bool flip_inward = false;
  // Also analyse the file's topology as given, before degenerate triangles are dropped (what
  // `lucent info` reports; costs one sort of the edges).
  bool analyze_file_topology = false;
};

struct ImportReport {
  std::string format;                         // "glTF", "PLY", "OBJ", "STL"
  std::optional<size_t> vertices_in_file;     // as declared by the file, where it says
  std::optional<size_t> triangles_in_file;    // after fan triangulation of polygons
  size_t degenerate_dropped = 0;
  size_t unused_dropped = 0;                  // vertices no triangle uses
  size_t skipped_primitives = 0;              // points and lines, which a surface cannot use
  bool normals_from_file = false;
  bool normals_generated = false;
  bool flipped = false;
  std::vector<std::string> notes;             // one line each, for the person who gave the file
  // How topology is read for this format (glTF splits vertices at seams, so it is welded).
  TopologyOptions topology_options;
  std::optional<Topology> file_topology;      // with ImportOptions::analyze_file_topology
};

struct ImportedMesh {
  Mesh mesh;
  ImportReport report;
};

// The peak memory an import takes (measured on binary PLY, STL and OBJ through Assimp and on GLB,
// with a margin): a file declaring more than memory_budget() allows is refused before it is read.
uint64_t import_memory_estimate(uint64_t triangles);  // OBJ, PLY, STL: from the declared count
uint64_t gltf_memory_estimate(uint64_t file_bytes);    // glTF: from the file's size

Result<ImportedMesh> import_mesh(const std::filesystem::path& path, const ImportOptions& options = {});

// Format-specific readers; import_mesh picks one by extension, then sanitises and finishes.
Result<ImportedMesh> read_gltf(const std::filesystem::path& path);
Result<ImportedMesh> read_with_assimp(const std::filesystem::path& path);

}  // namespace lucent
