// A UV atlas for meshes without usable UVs: charts grown over faces of similar normal, each
// flattened by projection onto its mean normal's plane and turned to its principal axes, then
// packed into the unit square by raster first-fit: each chart's texel footprint (every texel its
// triangles touch) goes to the lowest, then leftmost, place where it meets no texel that another
// chart reserved around itself (its footprint grown by the gutter), largest charts first, at the
// largest scale tried that fits. A mesh's own UVs are kept when they are valid (inside [0, 1], no flipped and no
// overlapping triangles).
//
// A projected chart can fold over itself on the scans: in a chart that covers a texel centre
// twice, the faces on both layers are peeled off and grown again with a narrower cone (0.7 of the
// angle), the rest is grown again as it was; after ten rounds what still folds is split into
// single triangles. The packing scale is searched in 3 % steps, then bisected four times. The
// share of the texture it uses on the Stanford scans is asserted by test_shared_bake and listed
// in the README.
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
  double mean_stretch = 1, max_stretch = 1;  // per triangle, 3D area / flattened area (area-weighted mean)
  double texels_per_unit = 0;  // the packing scale: texels at `resolution` per mesh unit (0: own UVs kept)
};

// Checks the mesh's UVs at `resolution`: every UV in [0, 1], one winding sign, no texel covered
// by two triangles. Returns the reason when they are not valid.
Status check_uvs(const Mesh& mesh, int resolution);

// Keeps valid UVs or makes new ones (vertices are split at chart borders; positions, normals
// and triangle order are kept).
Result<AtlasReport> make_atlas(Mesh& mesh, const AtlasOptions& options = {});

}  // namespace lucent::bake
