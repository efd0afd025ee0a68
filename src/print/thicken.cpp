#include "print/thicken.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <glm/geometric.hpp>

#include "core/topology.h"
#include "raytrace/embree_scene.h"
#include "raytrace/ray_scene.h"

namespace lucent::print {

namespace {

struct Thin {
  size_t triangle = 0, other = 0;
  float missing = 0;  // mesh units
};

// The thin places: the inward ray from each triangle's centroid meets a wall seen from inside
// (its outward normal along the ray) closer than `min_wall` (mesh units).
std::vector<Thin> thin_places(const Mesh& m, const raytrace::RayScene& scene, float min_wall, double& thinnest) {
  std::vector<Thin> out;
  const float eps = 1e-6f * scene.diagonal();
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  thinnest = std::numeric_limits<double>::infinity();
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const glm::vec3 &a = m.positions[m.indices[3 * t]], &b = m.positions[m.indices[3 * t + 1]], &c = m.positions[m.indices[3 * t + 2]];
    glm::vec3 n = glm::cross(b - a, c - a);
    const float nl = glm::length(n);
    if (!(nl > 0.0f)) continue;
    n /= nl;
    const glm::vec3 centre = (a + b + c) / 3.0f, dir = -n;
    RTCRayHit rh = raytrace::ray_hit(centre - n * eps, dir, 0.0f);
    rtcIntersect1(scene.impl().scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID || rh.hit.primID == t) continue;
    const uint32_t* h = &m.indices[3 * size_t(rh.hit.primID)];
    const glm::vec3 hn = glm::cross(m.positions[h[1]] - m.positions[h[0]], m.positions[h[2]] - m.positions[h[0]]);
    if (glm::dot(hn, dir) <= 0.0f) continue;
    const float d = rh.ray.tfar + eps;
    thinnest = std::min(thinnest, double(d));
    if (d < min_wall) out.push_back({t, size_t(rh.hit.primID), min_wall - d});
  }
  return out;
}

}  // namespace

Result<ThickenReport> thicken_thin_walls(Mesh& m, double mm_per_unit, double min_wall_mm, int max_rounds) {
  ThickenReport r;
  if (!(mm_per_unit > 0) || m.triangle_count() == 0) return r;
  const float min_wall = float(min_wall_mm / mm_per_unit);
  // Vertices split at UV seams move together: by position.
  const std::vector<uint32_t> welded = weld_positions(m.positions);
  const std::vector<glm::vec3> moved_from = m.positions;
  // The best round is kept: where pushing apart makes more thin places than it removes (features
  // thinner than the printer builds, not defects), the mesh goes back to its best state.
  std::vector<glm::vec3> best_positions = m.positions;
  size_t best_thin = std::numeric_limits<size_t>::max();
  double best_thinnest = 0;
  int best_round = 0;
  for (int round = 0; round <= max_rounds; ++round) {
    Result<std::unique_ptr<raytrace::RayScene>> scene = raytrace::RayScene::build(m);
    if (!scene) return scene.error();
    double thinnest = 0;
    const std::vector<Thin> thin = thin_places(m, **scene, min_wall, thinnest);
    if (round == 0) {
      r.thin_before = thin.size();
      r.thinnest_before_mm = std::isfinite(thinnest) ? thinnest * mm_per_unit : 0.0;
    }
    if (thin.size() < best_thin) {
      best_thin = thin.size();
      best_positions = m.positions;
      best_thinnest = std::isfinite(thinnest) ? thinnest * mm_per_unit : 0.0;
      best_round = round;
    }
    if (thin.empty() || round == max_rounds) break;
    // Each side moves out by half of what is missing (5 % more), the largest push a welded vertex
    // gets from any of its thin places.
    std::unordered_map<uint32_t, glm::vec3> push;
    auto add = [&](size_t tri, float amount) {
      const uint32_t* v = &m.indices[3 * tri];
      glm::vec3 n = glm::cross(m.positions[v[1]] - m.positions[v[0]], m.positions[v[2]] - m.positions[v[0]]);
      const float l = glm::length(n);
      if (!(l > 0)) return;
      n /= l;
      for (int k = 0; k < 3; ++k) {
        glm::vec3& p = push[welded[v[k]]];
        const glm::vec3 want = n * amount;
        if (glm::length(want) > glm::length(p)) p = want;
      }
    };
    for (const Thin& t : thin) {
      add(t.triangle, 0.525f * t.missing);
      add(t.other, 0.525f * t.missing);
    }
    for (uint32_t i = 0; i < m.positions.size(); ++i) {
      auto it = push.find(welded[i]);
      if (it == push.end()) continue;
      m.positions[i] += it->second;
    }
  }
  m.positions = best_positions;
  r.thin_after = best_thin;
  r.thinnest_after_mm = best_thinnest;
  r.rounds = best_round;
  // Vertices (by position) whose place changed.
  std::vector<char> counted(m.positions.size(), 0);
  for (uint32_t i = 0; i < m.positions.size(); ++i)
    if (moved_from[i] != m.positions[i] && !counted[welded[i]]) counted[welded[i]] = 1, ++r.vertices_moved;
  if (m.has_normals()) compute_smooth_normals(m);
  return r;
}

}  // namespace lucent::print
