// The built-in default scene: a procedural object that needs no file, used by `lucent demo` and
// by `lucent render` without a mesh.
#pragma once

#include "core/mesh.h"

namespace lucent {

struct DefaultSceneOptions {
  int subdivisions = 6;  // icosphere level: 20 * 4^level triangles (6 gives 81920)
};

// An icosphere of `radius` about the origin: the icosahedron, then `level` midpoint subdivisions
// projected to the sphere (20 * 4^level triangles), outward-wound, with exact (radial) normals.
Mesh make_icosphere(float radius, int level);

// A "finned urchin": a round body with six thin fins around its vertical axis, separated by
// deep crevices, and shallow bumps. Thin parts and crevices are where ambient occlusion and
// perceived translucency vary most. It is a radial displacement of an icosphere (star-shaped
// about the origin), so it is watertight, genus 0 and outward-wound by construction; the same
// options give the same mesh bit for bit. Y is up and it fits in [-1.25, 1.25]^3 (no unit:
// exporters scale it to a print size).
Mesh make_default_scene(const DefaultSceneOptions& options = {});

}  // namespace lucent
