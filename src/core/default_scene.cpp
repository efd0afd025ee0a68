#include "core/default_scene.h"

#include <cmath>
#include <cstdint>
#include <unordered_map>

#include <glm/geometric.hpp>

namespace lucent {

namespace {

// The surface radius in direction d (unit vector).
float radius(const glm::vec3& d) {
  const float phi = std::atan2(d.z, d.x);
  const float lat = 1.0f - d.y * d.y;                          // 0 at the poles, 1 at the equator
  const float c = std::max(0.0f, std::cos(6.0f * phi));
  const float fin = std::pow(c, 6.0f) * std::pow(lat, 2.0f);   // thin, tallest at the equator
  const float bumps = std::sin(3.0f * d.x + 0.5f) * std::sin(4.0f * d.y) * std::sin(5.0f * d.z + 1.0f);
  return 0.6f + 0.5f * fin + 0.05f * bumps;
}

}  // namespace

Mesh make_icosphere(float r, int level) {
  // Icosahedron, then midpoint subdivision projected to the unit sphere.
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  std::vector<glm::vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                              {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (glm::vec3& p : v) p = glm::normalize(p);
  std::vector<uint32_t> f = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4,
                             11, 10, 2, 10, 7, 6, 7, 1, 8, 3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8,
                             3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1};
  for (int l = 0; l < level; ++l) {
    std::unordered_map<uint64_t, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      const uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
      auto [it, inserted] = mid.try_emplace(key, uint32_t(v.size()));
      if (inserted) v.push_back(glm::normalize(v[a] + v[b]));
      return it->second;
    };
    std::vector<uint32_t> g;
    g.reserve(f.size() * 4);
    for (size_t i = 0; i < f.size(); i += 3) {
      const uint32_t a = f[i], b = f[i + 1], c = f[i + 2];
      const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      g.insert(g.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    f = std::move(g);
  }
  Mesh m;
  m.normals = v;
  m.positions.reserve(v.size());
  for (const glm::vec3& d : v) m.positions.push_back(d * r);
  m.indices = std::move(f);
  m.submeshes.push_back({"sphere", 0, uint32_t(m.indices.size())});
  return m;
}

Mesh make_default_scene(const DefaultSceneOptions& options) {
  const Mesh sphere = make_icosphere(1.0f, options.subdivisions);
  const std::vector<glm::vec3>& v = sphere.normals;  // unit directions
  std::vector<uint32_t> f = sphere.indices;
  Mesh mesh;
  mesh.positions.reserve(v.size());
  for (const glm::vec3& d : v) mesh.positions.push_back(d * radius(d));
  mesh.indices = std::move(f);
  mesh.submeshes.push_back({"default_scene", 0, uint32_t(mesh.indices.size())});
  compute_smooth_normals(mesh);
  return mesh;
}

}  // namespace lucent
