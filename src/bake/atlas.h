// A UV atlas for meshes without usable UVs: charts grown over faces of similar normal, each
// flattened by projection onto its mean normal's plane, packed by shelves into the unit square
// with a gutter of texels between charts. A mesh's own UVs are kept when they are valid (inside
// [0, 1], no flipped and no overlapping triangles).
//
// A projected chart can fold over itself on the scans: charts that cover a texel twice are grown
// again with a narrower cone, then split into single triangles, over up to sixteen rounds of
// packing. A first version, measured on the Stanford meshes at 2048: 28-37 % utilisation (the goal
// is 60 %) and no overlaps (test_shared_bake). Open work of the baking issue: flattening that does
// not fold in the first place (LSCM or ABF) and a packer that fills the holes between charts.
#pragma once

#include "core/mesh.h"
#include "core/result.h"

namespace lucent::bake {

struct AtlasOptions {
  int resolution = 2048;    // the bake resolution the gutter is measured in
  int gutter = 4;           // texels between charts, at least
  float max_angle_deg = 50; // a chart's faces stay within this angle of its seed's normal
};

struct AtlasReport {
  bool kept_own_uvs = false;
  int charts = 0;
  double utilization = 0;   // share of the square's texels covered by triangles
  double mean_stretch = 1, max_stretch = 1;  // per triangle, 3D area / UV area normalised to the mesh
};

// Checks the mesh's UVs at `resolution`: every UV in [0, 1], one winding sign, no texel covered
// by two triangles. Returns the reason when they are not valid.
Status check_uvs(const Mesh& mesh, int resolution);

// Keeps valid UVs or makes new ones (vertices are split at chart borders; positions, normals
// and triangle order are kept).
Result<AtlasReport> make_atlas(Mesh& mesh, const AtlasOptions& options = {});

}  // namespace lucent::bake
