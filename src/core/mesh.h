// The one mesh model every stage reads: indexed triangles with optional normals and UV0,
// node transforms already applied, submeshes as index ranges.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "core/result.h"

namespace lucent {

struct Submesh {
  std::string name;
  uint32_t first_index = 0;  // into Mesh::indices
  uint32_t index_count = 0;  // a multiple of 3
};

struct Bounds {
  glm::vec3 lo{0.0f}, hi{0.0f};
  glm::vec3 extent() const { return hi - lo; }
  glm::vec3 centre() const { return 0.5f * (lo + hi); }
  float diagonal() const;
};

struct Mesh {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  // empty, or one per position
  std::vector<glm::vec2> uvs;      // empty, or one per position (UV0). (0, 0) is the image's
                                   // bottom-left corner (OBJ, OpenGL); glTF's are flipped on import
  std::vector<uint32_t> indices;   // three per triangle
  std::vector<Submesh> submeshes;  // cover indices; one whole-mesh entry at least

  size_t vertex_count() const { return positions.size(); }
  size_t triangle_count() const { return indices.size() / 3; }
  bool has_normals() const { return !normals.empty(); }
  bool has_uvs() const { return !uvs.empty(); }
};

Bounds compute_bounds(const Mesh& mesh);

// Signed volume by the divergence theorem: positive when the faces are wound outward (CCW seen
// from outside). Only meaningful for closed meshes; for open ones it is the volume of the cone
// fan from the origin.
double signed_volume(const Mesh& mesh);

// Reverses every triangle's winding and negates the normals.
void flip_winding(Mesh& mesh);

// Smooth, area-weighted vertex normals (the cross product's length is twice the area, so summing
// unnormalised face normals weights by area). Vertices with no usable face get (0, 0, 1).
void compute_smooth_normals(Mesh& mesh);

// What sanitize_mesh removed.
struct SanitizeReport {
  size_t degenerate_triangles = 0;
  size_t unused_vertices = 0;
  size_t zero_normals_replaced = 0;
};

// Refuses (bad input) what no stage can use: no triangles, an index out of range, a NaN or
// infinite position, normal or UV, attribute arrays of the wrong length. `source` names the file.
Status validate_mesh(const Mesh& mesh, const std::string& source);

// Cleans a valid mesh: drops degenerate triangles (a repeated index or zero area relative to the
// mesh's size) and vertices that no triangle uses, normalises normals (zero-length ones get the
// face normal). Refused when nothing is left.
Result<SanitizeReport> clean_mesh(Mesh& mesh, const std::string& source);

// validate_mesh, then clean_mesh.
Result<SanitizeReport> sanitize_mesh(Mesh& mesh, const std::string& source);

}  // namespace lucent
