// Pre-flight for full-colour printers (Mimaki, Stratasys J-series, HP): what the printer's software
// would refuse or repair, found before anything is written. The mesh is checked as it will be
// printed: positions welded, in millimetres, Z up.
#pragma once

#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "core/mesh.h"
#include "core/result.h"

namespace lucent::print {

struct Place {
  size_t triangle = 0;
  glm::vec3 point_mm{0};
  float thickness_mm = 0;  // for thin walls
};

struct PreflightOptions {
  double min_wall_mm = 0.5;       // the printers' minimum wall
  size_t max_wall_samples = 50000;  // triangles whose thickness is ray-cast (evenly spread)
};

struct PreflightReport {
  size_t vertices = 0, triangles = 0;
  size_t degenerate_removed = 0;      // after welding: zero-area and repeated-corner faces
  size_t boundary_edges = 0, holes = 0, nonmanifold_edges = 0, misoriented_edges = 0, components = 0;
  bool flipped_inward = false;        // the whole mesh was wound inward and was turned
  size_t wall_samples = 0, thin_walls = 0;
  size_t touching = 0;                // of the thin ones, under 1 % of the minimum: surfaces that touch or cross
  double min_thickness_mm = 0;        // of the samples that hit the opposite wall
  double min_wall_mm = 0.5;
  std::vector<Place> thin_places;     // up to 10, thinnest first
  std::vector<Place> boundary_places; // up to 10 boundary edges' midpoints
  std::vector<Place> nonmanifold_places;

  bool printable() const {
    return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0 && thin_walls == 0;
  }
  std::vector<std::string> problems() const;  // one line each; empty when printable
};

// Welds exactly equal positions (UV seams split vertices; a print needs one closed surface),
// drops faces that collapse, and returns the solid: positions and triangles only. `corner_of`
// maps each kept triangle corner (3 per triangle) to the vertex of `mesh` it came from, so that
// per-corner UVs can follow.
struct Solid {
  std::vector<glm::vec3> positions;
  std::vector<uint32_t> indices;
  std::vector<uint32_t> corner_source;  // per corner: the original vertex index
  size_t degenerate_removed = 0;
};
Solid weld(const Mesh& mesh);

// Runs every check on the welded solid (already in millimetres). Turns an inward solid outward.
PreflightReport preflight(Solid& solid, const PreflightOptions& options);

std::string format_preflight_text(const PreflightReport& r, const std::string& name);
std::string format_preflight_json(const PreflightReport& r);

}  // namespace lucent::print
