// Repair of scanned meshes for print, in the order a person preparing one would work: weld
// coincident vertices, collapse slivers and drop degenerate and duplicate faces, split pinch
// points (one vertex shared by surfaces that meet only there) and move the copies apart, fill the
// holes up to a size, make the winding consistent and outward; and say what changed. Normals are
// dropped; UVs are kept per corner when asked (a baked mesh's atlas), else dropped (the bake makes
// its own).
#pragma once

#include <string>
#include <vector>

#include "core/mesh.h"
#include "core/result.h"
#include "core/topology.h"

namespace lucent {

struct RepairOptions {
  // Vertices closer than this fraction of the bounding box's diagonal are welded (0: only equal
  // positions).
  double weld_tolerance = 0.0;
  // A triangle whose area is below this fraction of the diagonal squared is a sliver: its
  // shortest edge is collapsed.
  double sliver_area = 1e-10;
  // Holes of at most this many boundary edges are filled (the Stanford bunny's largest has 90
  // or so); bigger ones are reported and left.
  size_t max_hole_edges = 1000;
  // Pinch points are split; each copy moves this fraction of the diagonal into its own sheet.
  bool split_pinches = true;
  double pinch_offset = 2e-4;
  bool orient = true;
  // Keep the input's UVs per corner (vertices split where their corners' UVs differ).
  bool keep_uvs = false;
};

struct RepairReport {
  size_t vertices_in = 0, triangles_in = 0;
  size_t welded = 0;             // vertices merged into another
  size_t unused_removed = 0;     // vertices no triangle used
  size_t degenerate_removed = 0; // triangles with a repeated vertex (after welding)
  size_t slivers_collapsed = 0;  // near-zero-area triangles whose shortest edge was collapsed
  size_t duplicate_faces_removed = 0;  // the same three vertices again (the first kept)
  size_t opposite_pairs_removed = 0;   // the same three vertices wound both ways: a zero-thickness fin
  size_t pinch_vertices_split = 0;     // copies added where surfaces met at one vertex
  size_t holes_filled = 0, hole_triangles_added = 0, hole_vertices_added = 0;
  size_t holes_left = 0, largest_hole_left = 0;  // bigger than max_hole_edges
  size_t faces_flipped = 0;       // to agree with their neighbours
  size_t components_flipped = 0;  // closed components wound inward, turned outward
  size_t vertices_out = 0, triangles_out = 0;
  Topology before, after;
  std::vector<std::string> notes;
  bool changed() const;
};

Result<Mesh> repair_mesh(const Mesh& mesh, const RepairOptions& options, RepairReport& report);

std::string format_repair_text(const RepairReport& r, const std::string& name);
std::string format_repair_json(const RepairReport& r, const std::string& name);

}  // namespace lucent
