#include "print/preflight.h"
#include "core/hash.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>
#include <unordered_map>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "raytrace/embree_scene.h"
#include "raytrace/sampling.h"
#include "core/topology.h"

namespace lucent::print {

namespace {
uint64_t edge_key(uint32_t a, uint32_t b) { return a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a; }

std::string place_text(const Place& p) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "triangle %zu at (%.2f, %.2f, %.2f) mm", p.triangle, double(p.point_mm.x),
                double(p.point_mm.y), double(p.point_mm.z));
  return buf;
}
}  // namespace

Solid weld(const Mesh& mesh) {
  Solid s;
  std::vector<uint32_t> first;
  const std::vector<uint32_t> remap = weld_positions(mesh.positions, &first);
  for (uint32_t i : first) s.positions.push_back(mesh.positions[i]);
  const double diag = compute_bounds(mesh).diagonal();
  const double min_area2 = std::pow(1e-12 * diag * diag, 2.0);
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    const uint32_t* v = &mesh.indices[3 * t];
    const uint32_t a = remap[v[0]], b = remap[v[1]], c = remap[v[2]];
    const glm::dvec3 e1 = glm::dvec3(s.positions[b]) - glm::dvec3(s.positions[a]),
                     e2 = glm::dvec3(s.positions[c]) - glm::dvec3(s.positions[a]);
    const glm::dvec3 n = glm::cross(e1, e2);
    if (a == b || b == c || a == c || glm::dot(n, n) <= min_area2) {
      ++s.degenerate_removed;
      continue;
    }
    s.indices.insert(s.indices.end(), {a, b, c});
    s.corner_source.insert(s.corner_source.end(), {v[0], v[1], v[2]});
  }
  return s;
}

PreflightReport preflight(Solid& s, const PreflightOptions& o) {
  PreflightReport r;
  r.min_wall_mm = o.min_wall_mm;
  r.degenerate_removed = s.degenerate_removed;
  Mesh m;
  m.positions = s.positions;
  m.indices = s.indices;
  r.vertices = m.positions.size();
  r.triangles = m.triangle_count();
  if (r.triangles == 0) return r;
  Topology topo = analyze_topology(m);
  if (topo.inward()) {  // turned outward: the printer would print it inside out otherwise
    for (size_t t = 0; t < s.indices.size(); t += 3) {
      std::swap(s.indices[t + 1], s.indices[t + 2]);
      std::swap(s.corner_source[t + 1], s.corner_source[t + 2]);
    }
    m.indices = s.indices;
    r.flipped_inward = true;
    topo = analyze_topology(m);
  }
  r.boundary_edges = topo.boundary_edges;
  r.holes = topo.boundary_loops;
  r.nonmanifold_edges = topo.nonmanifold_edges;
  r.misoriented_edges = topo.misoriented_edges;
  r.components = topo.components;
  // Where: the first boundary and non-manifold edges, by their midpoints.
  std::unordered_map<uint64_t, std::pair<uint32_t, size_t>> edges;  // -> (uses, a triangle)
  for (size_t t = 0; t < r.triangles; ++t)
    for (int k = 0; k < 3; ++k) {
      auto& e = edges[edge_key(s.indices[3 * t + size_t(k)], s.indices[3 * t + size_t((k + 1) % 3)])];
      ++e.first;
      e.second = t;
    }
  for (const auto& [key, use] : edges) {
    const glm::vec3 mid = 0.5f * (s.positions[key >> 32] + s.positions[key & 0xffffffffu]);
    if (use.first == 1 && r.boundary_places.size() < 10) r.boundary_places.push_back({use.second, mid, 0});
    if (use.first >= 3 && r.nonmanifold_places.size() < 10) r.nonmanifold_places.push_back({use.second, mid, 0});
  }
  auto by_triangle = [](const Place& a, const Place& b) { return a.triangle < b.triangle; };
  std::sort(r.boundary_places.begin(), r.boundary_places.end(), by_triangle);
  std::sort(r.nonmanifold_places.begin(), r.nonmanifold_places.end(), by_triangle);

  // Thin walls: from the centroid of evenly spread triangles, a ray into the solid; the distance
  // to the wall it meets from inside is the thickness there.
  Result<std::unique_ptr<raytrace::RayScene>> scene = raytrace::RayScene::build(m);
  if (!scene) return r;
  const float eps = 1e-6f * (*scene)->diagonal();
  const size_t stride = std::max<size_t>(1, r.triangles / std::max<size_t>(1, o.max_wall_samples));
  std::vector<Place> thin;
  double min_t = std::numeric_limits<double>::infinity();
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  for (size_t t = 0; t < r.triangles; t += stride) {
    const glm::vec3 &a = s.positions[s.indices[3 * t]], &b = s.positions[s.indices[3 * t + 1]],
                    &c = s.positions[s.indices[3 * t + 2]];
    glm::vec3 n = glm::cross(b - a, c - a);
    const float nl = glm::length(n);
    if (!(nl > 0.0f)) continue;
    n /= nl;
    const glm::vec3 centre = (a + b + c) / 3.0f, origin = centre - n * eps, dir = -n;
    RTCRayHit rh = raytrace::ray_hit(origin, dir, 0.0f);
    rtcIntersect1((*scene)->impl().scene, &ctx, &rh);
    ++r.wall_samples;
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID || rh.hit.primID == t) continue;
    // Only a wall met from inside (its outward normal along the ray) bounds the solid here.
    const uint32_t* h = &s.indices[3 * size_t(rh.hit.primID)];
    const glm::vec3 hn = glm::cross(s.positions[h[1]] - s.positions[h[0]], s.positions[h[2]] - s.positions[h[0]]);
    if (glm::dot(hn, dir) <= 0.0f) continue;
    const double thickness = double(rh.ray.tfar) + double(eps);
    min_t = std::min(min_t, thickness);
    if (thickness < o.min_wall_mm) thin.push_back({t, centre, float(thickness)});
    if (thickness < 0.01 * o.min_wall_mm) ++r.touching;
  }
  r.thin_walls = thin.size();
  r.min_thickness_mm = std::isfinite(min_t) ? min_t : 0.0;
  std::sort(thin.begin(), thin.end(), [](const Place& x, const Place& y) { return x.thickness_mm < y.thickness_mm; });
  thin.resize(std::min<size_t>(thin.size(), 10));
  r.thin_places = thin;
  return r;
}

std::vector<std::string> PreflightReport::problems() const {
  std::vector<std::string> p;
  char buf[256];
  if (boundary_edges) {
    std::snprintf(buf, sizeof buf, "%zu boundary edges in %zu holes (the surface is not closed), first at %s", boundary_edges,
                  holes, place_text(boundary_places.front()).c_str());
    p.push_back(buf);
  }
  if (nonmanifold_edges) {
    std::snprintf(buf, sizeof buf, "%zu non-manifold edges (three or more faces meet), first at %s", nonmanifold_edges,
                  place_text(nonmanifold_places.front()).c_str());
    p.push_back(buf);
  }
  if (misoriented_edges) {
    std::snprintf(buf, sizeof buf, "%zu edges between faces wound opposite ways (inconsistent orientation)", misoriented_edges);
    p.push_back(buf);
  }
  if (thin_walls) {
    std::snprintf(buf, sizeof buf, "%zu of %zu sampled places are thinner than %.2f mm (thinnest %.3f mm at %s)", thin_walls,
                  wall_samples, min_wall_mm, double(thin_places.front().thickness_mm),
                  place_text(thin_places.front()).c_str());
    p.push_back(buf);
    if (touching) {
      std::snprintf(buf, sizeof buf, "%zu of those are under %.4f mm: surfaces that touch or cross each other there",
                    touching, 0.01 * min_wall_mm);
      p.push_back(buf);
    }
  }
  return p;
}

std::string format_preflight_text(const PreflightReport& r, const std::string& name) {
  std::ostringstream o;
  o << "Pre-flight of " << name << ": " << (r.printable() ? "printable" : "NOT printable") << "\n"
    << "  vertices " << r.vertices << ", triangles " << r.triangles << ", components " << r.components << "\n"
    << "  degenerate faces removed: " << r.degenerate_removed << "\n"
    << "  boundary edges: " << r.boundary_edges << " (holes " << r.holes << ")\n"
    << "  non-manifold edges: " << r.nonmanifold_edges << "\n"
    << "  inconsistently wound edges: " << r.misoriented_edges << "\n"
    << "  orientation: " << (r.flipped_inward ? "was inward, turned outward" : "outward") << "\n";
  char buf[160];
  std::snprintf(buf, sizeof buf, "  walls: %zu sampled, %zu thinner than %.2f mm, thinnest %.3f mm\n", r.wall_samples,
                r.thin_walls, r.min_wall_mm, r.min_thickness_mm);
  o << buf;
  for (const std::string& p : r.problems()) o << "  problem: " << p << "\n";
  for (const Place& p : r.thin_places) {
    std::snprintf(buf, sizeof buf, "    thin: %.3f mm at ", double(p.thickness_mm));
    o << buf << place_text(p) << "\n";
  }
  for (const Place& p : r.boundary_places) o << "    boundary edge: " << place_text(p) << "\n";
  for (const Place& p : r.nonmanifold_places) o << "    non-manifold edge: " << place_text(p) << "\n";
  return o.str();
}

std::string format_preflight_json(const PreflightReport& r) {
  auto places = [](const std::vector<Place>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const Place& p : v)
      a.push_back({{"triangle", p.triangle}, {"point_mm", {p.point_mm.x, p.point_mm.y, p.point_mm.z}},
                   {"thickness_mm", p.thickness_mm}});
    return a;
  };
  nlohmann::json j = {{"printable", r.printable()}, {"problems", r.problems()}, {"vertices", r.vertices},
                      {"triangles", r.triangles}, {"components", r.components},
                      {"degenerate_faces_removed", r.degenerate_removed}, {"boundary_edges", r.boundary_edges},
                      {"holes", r.holes}, {"nonmanifold_edges", r.nonmanifold_edges},
                      {"misoriented_edges", r.misoriented_edges}, {"flipped_inward", r.flipped_inward},
                      {"walls", {{"min_wall_mm", r.min_wall_mm}, {"samples", r.wall_samples}, {"thin", r.thin_walls},
                                 {"min_thickness_mm", r.min_thickness_mm}, {"touching", r.touching}, {"thinnest", places(r.thin_places)}}},
                      {"boundary_places", places(r.boundary_places)}, {"nonmanifold_places", places(r.nonmanifold_places)}};
  return j.dump(2) + "\n";
}

}  // namespace lucent::print
