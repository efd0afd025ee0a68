// Thickness: how much material lies behind a surface point, the quantity the translucent shader
// attenuates light from behind with (issue 18: the paper assumes it constant). At a point p with
// outward normal n: the cosine-weighted mean distance from p through the solid, over the inward
// hemisphere about -n, to the first surface met from inside. A ray that leaves through a hole, or
// meets a face from outside first (a pinched or non-manifold part), counts as `max_distance`.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "raytrace/ray_scene.h"

namespace lucent::raytrace {

struct ThicknessOptions {
  int samples = 64;            // directions per point, stratified (a square number is best)
  int smoothing = 2;           // vertex_thickness: passes of averaging each vertex with its neighbours' mean
  uint64_t seed = 1;
  float max_distance = 0.0f;   // 0: the scene's diagonal
  int threads = 0;             // 0: all cores
};

// `passes` of x <- (x + mean of the one-ring neighbours) / 2 over a per-vertex value.
std::vector<float> smooth_over_edges(const Mesh& mesh, std::vector<float> values, int passes);

// One point (mesh units). `index` picks the point's own stream of directions.
float thickness_at(const RayScene& scene, const glm::vec3& p, const glm::vec3& n, uint64_t index,
                   const ThicknessOptions& o);

// At every vertex of `mesh` (its normals; face normals averaged where it has none), in mesh
// units, the same for a seed whatever the thread count; then `smoothing` passes of
// x <- (x + mean of the neighbours) / 2, which take out the sampling noise that exp(-sigma d)
// would show as streaks, and keep what varies over several edges.
std::vector<float> vertex_thickness(const RayScene& scene, const Mesh& mesh, const ThicknessOptions& o = {});

}  // namespace lucent::raytrace
