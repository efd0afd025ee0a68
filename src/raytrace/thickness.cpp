#include "raytrace/thickness.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "core/hash.h"
#include "core/parallel.h"
#include "raytrace/embree_scene.h"
#include "raytrace/sampling.h"

namespace lucent::raytrace {

float thickness_at(const RayScene& scene, const glm::vec3& p, const glm::vec3& n_in, uint64_t index,
                   const ThicknessOptions& o) {
  const float max_d = o.max_distance > 0.0f ? o.max_distance : scene.diagonal();
  const float nl = glm::length(n_in);
  if (!(nl > 0.0f) || !std::isfinite(nl)) return max_d;
  const glm::vec3 inward = -n_in / nl;
  glm::vec3 t, b;
  basis(inward, t, b);
  const float eps = 1e-5f * scene.diagonal();
  const int samples = std::max(1, o.samples);
  const int side = std::max(1, int(std::sqrt(double(samples))));
  SplitMix64 rng{mix64(o.seed * kGoldenGamma ^ index)};
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  double sum = 0.0;
  for (int k = 0; k < samples; ++k) {
    // Stratified over a side x side grid while it lasts, then plain random.
    const int cell = k < side * side ? k : -1;
    const double u1 = cell >= 0 ? (double(cell % side) + rng.uniform()) / side : rng.uniform();
    const double u2 = cell >= 0 ? (double(cell / side) + rng.uniform()) / side : rng.uniform();
    const glm::vec3 d = cosine_direction(u1, u2, t, b, inward);
    RTCRayHit rh = ray_hit(p + inward * eps, d, 0.0f);
    rh.ray.tfar = max_d;
    rtcIntersect1(scene.impl().scene, &ctx, &rh);
    float dist = max_d;
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
      // Met from inside: the face's outward normal points along the ray.
      const glm::vec3 ng(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
      if (glm::dot(ng, d) > 0.0f) dist = std::min(rh.ray.tfar + eps, max_d);
    }
    sum += double(dist);
  }
  return float(sum / samples);
}

std::vector<float> vertex_thickness(const RayScene& scene, const Mesh& mesh, const ThicknessOptions& o) {
  std::vector<glm::vec3> normals = mesh.normals;
  if (normals.size() != mesh.positions.size()) {  // no normals: area-weighted face normals
    normals.assign(mesh.positions.size(), glm::vec3(0.0f));
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3) {
      const uint32_t a = mesh.indices[i], b = mesh.indices[i + 1], c = mesh.indices[i + 2];
      const glm::vec3 fn = glm::cross(mesh.positions[b] - mesh.positions[a], mesh.positions[c] - mesh.positions[a]);
      normals[a] += fn;
      normals[b] += fn;
      normals[c] += fn;
    }
  }
  std::vector<float> out(mesh.positions.size(), 0.0f);
  parallel_for(mesh.positions.size(), o.threads, [&](size_t i) { out[i] = thickness_at(scene, mesh.positions[i], normals[i], i, o); });
  return smooth_over_edges(mesh, std::move(out), o.smoothing);
}

std::vector<float> smooth_over_edges(const Mesh& mesh, std::vector<float> out, int passes) {
  if (out.size() != mesh.positions.size()) return out;
  std::vector<double> sum(out.size());
  std::vector<int> count(out.size());
  for (int pass = 0; pass < passes; ++pass) {
    std::fill(sum.begin(), sum.end(), 0.0);
    std::fill(count.begin(), count.end(), 0);
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3)
      for (int e = 0; e < 3; ++e) {
        const uint32_t a = mesh.indices[i + size_t(e)], b = mesh.indices[i + size_t((e + 1) % 3)];
        sum[a] += out[b];
        ++count[a];
        sum[b] += out[a];
        ++count[b];
      }
    for (size_t v = 0; v < out.size(); ++v)
      if (count[v] > 0) out[v] = float(0.5 * (double(out[v]) + sum[v] / count[v]));
  }
  return out;
}

}  // namespace lucent::raytrace
