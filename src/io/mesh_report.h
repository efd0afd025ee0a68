// What `lucent info` reports about a mesh file, as a plain struct, text and JSON.
#pragma once

#include <string>

#include "core/topology.h"
#include "io/mesh_import.h"

namespace lucent {

struct MeshReport {
  std::string file;
  ImportReport import;
  size_t vertices = 0, triangles = 0, submeshes = 0;
  Bounds bounds;
  std::string units_guess;
  bool has_normals = false, has_uvs = false;
  Topology topology;        // of the file as given (of the mesh, where the file's was not analysed)
  Topology clean_topology;  // after degenerate triangles and unused vertices were dropped
};

MeshReport make_mesh_report(const std::string& file, const ImportedMesh& imported);

// A guess from the bounding-box diagonal, with the reason in words.
std::string guess_units(float diagonal);

std::string format_text(const MeshReport& report);
std::string format_json(const MeshReport& report);  // pretty-printed, with a trailing newline

}  // namespace lucent
