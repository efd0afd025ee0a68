#include "bake/atlas.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "bake/texels.h"

namespace lucent::bake {

namespace {

double uv_area2(const Mesh& m, size_t t) {  // twice the signed UV area
  const glm::dvec2 a = m.uvs[m.indices[3 * t]], b = m.uvs[m.indices[3 * t + 1]], c = m.uvs[m.indices[3 * t + 2]];
  return (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
}

// Calls f(texel index) for every texel centre inside the triangle v (pixel space, rows from the top).
template <class F>
void for_each_centre(const glm::dvec2 v[3], int res, F&& f) {
  const double den = (v[1].y - v[2].y) * (v[0].x - v[2].x) + (v[2].x - v[1].x) * (v[0].y - v[2].y);
  if (std::abs(den) < 1e-300) return;
  const int x0 = std::max(0, int(std::floor(std::min({v[0].x, v[1].x, v[2].x})))),
            x1 = std::min(res - 1, int(std::floor(std::max({v[0].x, v[1].x, v[2].x}))));
  const int y0 = std::max(0, int(std::floor(std::min({v[0].y, v[1].y, v[2].y})))),
            y1 = std::min(res - 1, int(std::floor(std::max({v[0].y, v[1].y, v[2].y}))));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double px = x + 0.5, py = y + 0.5;
      const double a = ((v[1].y - v[2].y) * (px - v[2].x) + (v[2].x - v[1].x) * (py - v[2].y)) / den;
      const double b = ((v[2].y - v[0].y) * (px - v[2].x) + (v[0].x - v[2].x) * (py - v[2].y)) / den;
      // Strictly inside: a centre on an edge shared by two triangles is no overlap.
      if (a <= 0 || b <= 0 || a + b >= 1) continue;
      f(size_t(y) * size_t(res) + size_t(x));
    }
}

struct Chart {
  std::vector<uint32_t> faces;
  glm::dvec3 axis{0.0};
  std::vector<glm::dvec2> corner;  // per face corner, in world units, rotated to the tightest box
  glm::dvec2 lo{0.0}, hi{0.0};
  glm::dvec2 offset{0.0};          // where packing put it, in texels
  double cos_max = 0.0;            // the cone it was grown with
};

}  // namespace

Status check_uvs(const Mesh& mesh, int res) {
  if (!mesh.has_uvs()) return Error::bad_input("the mesh has no UVs");
  for (size_t i = 0; i < mesh.uvs.size(); ++i) {
    const glm::vec2 uv = mesh.uvs[i];
    if (!(uv.x >= 0 && uv.x <= 1 && uv.y >= 0 && uv.y <= 1))
      return Error::bad_input("UV of vertex " + std::to_string(i) + " lies outside [0, 1]");
  }
  size_t pos = 0, neg = 0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) (uv_area2(mesh, t) >= 0 ? pos : neg) += 1;
  if (pos && neg) return Error::bad_input(std::to_string(std::min(pos, neg)) + " triangles are flipped in UV space");
  // Overlaps: a texel centre inside two triangles (one pass, a counter per texel).
  std::vector<uint8_t> hits(size_t(res) * size_t(res), 0);
  size_t overlaps = 0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t) {
    glm::dvec2 v[3];
    for (int k = 0; k < 3; ++k) {
      const glm::vec2 uv = mesh.uvs[mesh.indices[3 * t + size_t(k)]];
      v[k] = glm::dvec2(uv.x * res, (1.0 - uv.y) * res);
    }
    for_each_centre(v, res, [&](size_t id) {
      if (hits[id]++) ++overlaps;
    });
  }
  if (overlaps) return Error::bad_input(std::to_string(overlaps) + " texels are covered by two triangles (overlapping UVs)");
  return {};
}

Result<AtlasReport> make_atlas(Mesh& mesh, const AtlasOptions& o) {
  AtlasReport rep;
  if (mesh.has_uvs() && check_uvs(mesh, std::min(o.resolution, 1024)).ok()) {
    rep.kept_own_uvs = true;
    if (!mesh.has_normals()) compute_smooth_normals(mesh);
    rep.utilization = double(rasterize_texels(mesh, o.resolution).fully_covered) / (double(o.resolution) * o.resolution);
    return rep;
  }
  if (!mesh.has_normals()) compute_smooth_normals(mesh);
  const size_t nt = mesh.triangle_count();
  // Face normals and areas.
  std::vector<glm::dvec3> fn(nt);
  std::vector<double> area(nt);
  for (size_t t = 0; t < nt; ++t) {
    const glm::dvec3 a(mesh.positions[mesh.indices[3 * t]]), b(mesh.positions[mesh.indices[3 * t + 1]]),
        c(mesh.positions[mesh.indices[3 * t + 2]]);
    const glm::dvec3 n = glm::cross(b - a, c - a);
    area[t] = 0.5 * glm::length(n);
    fn[t] = area[t] > 0 ? n / (2 * area[t]) : glm::dvec3(0, 0, 1);
  }
  // Face adjacency over edges of exactly welded positions.
  std::vector<uint32_t> weld(mesh.positions.size());
  {
    std::unordered_map<std::string, uint32_t> seen;
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      const glm::vec3& p = mesh.positions[i];
      std::string key(reinterpret_cast<const char*>(&p), sizeof p);
      weld[i] = seen.try_emplace(key, uint32_t(seen.size())).first->second;
    }
  }
  std::unordered_map<uint64_t, std::vector<uint32_t>> edge_faces;
  for (uint32_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = weld[mesh.indices[3 * t + size_t(k)]], b = weld[mesh.indices[3 * t + size_t((k + 1) % 3)]];
      edge_faces[(uint64_t(std::min(a, b)) << 32) | std::max(a, b)].push_back(t);
    }
  std::vector<std::vector<uint32_t>> adj(nt);
  for (const auto& [e, faces] : edge_faces)
    if (faces.size() == 2) {
      adj[faces[0]].push_back(faces[1]);
      adj[faces[1]].push_back(faces[0]);
    }
  // Grow charts from seeds in face order, within the angle of the seed's normal, over `faces`.
  std::vector<int32_t> chart_of(nt, -1);
  std::vector<uint8_t> allowed(nt, 0);
  auto grow = [&](const std::vector<uint32_t>& faces, double cos_max, std::vector<Chart>& out) {
    for (uint32_t f : faces) {
      allowed[f] = 1;
      chart_of[f] = -1;
    }
    for (uint32_t seed : faces) {
      if (chart_of[seed] >= 0) continue;
      Chart c;
      c.cos_max = cos_max;
      const int32_t id = int32_t(out.size()) + 1000000000;  // marks "taken in this growth"
      std::vector<uint32_t> stack{seed};
      chart_of[seed] = id;
      while (!stack.empty()) {
        const uint32_t f = stack.back();
        stack.pop_back();
        c.faces.push_back(f);
        c.axis += fn[f] * area[f];
        for (uint32_t g : adj[f])
          if (allowed[g] && chart_of[g] < 0 && glm::dot(fn[g], fn[seed]) >= cos_max) {
            chart_of[g] = id;
            stack.push_back(g);
          }
      }
      const double al = glm::length(c.axis);
      c.axis = al > 0 ? c.axis / al : fn[seed];
      out.push_back(std::move(c));
    }
    for (uint32_t f : faces) allowed[f] = 0;
  };
  std::vector<Chart> charts;
  {
    std::vector<uint32_t> all(nt);
    std::iota(all.begin(), all.end(), 0u);
    grow(all, std::cos(double(o.max_angle_deg) * 3.14159265358979 / 180.0), charts);
  }
  double s = 0;
  const double res = o.resolution;
  for (int round = 0;; ++round) {
  // Flatten: project onto the plane of the chart's mean normal, then turn to the principal axes
  // so that the bounding box is tight.
  for (Chart& c : charts) {
    if (!c.corner.empty()) continue;  // flattened in an earlier round
    const glm::dvec3 n = c.axis;
    const glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 t = glm::normalize(glm::cross(helper, n)), b = glm::cross(n, t);
    c.corner.resize(c.faces.size() * 3);
    glm::dvec2 mean(0.0);
    for (size_t i = 0; i < c.faces.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const glm::dvec3 p(mesh.positions[mesh.indices[3 * c.faces[i] + size_t(k)]]);
        c.corner[3 * i + size_t(k)] = {glm::dot(p, t), glm::dot(p, b)};
        mean += c.corner[3 * i + size_t(k)];
      }
    mean /= double(c.corner.size());
    double sxx = 0, syy = 0, sxy = 0;
    for (const glm::dvec2& q : c.corner) {
      const glm::dvec2 d = q - mean;
      sxx += d.x * d.x;
      syy += d.y * d.y;
      sxy += d.x * d.y;
    }
    const double angle = 0.5 * std::atan2(2 * sxy, sxx - syy);
    const double ca = std::cos(angle), sa = std::sin(angle);
    c.lo = glm::dvec2(1e300);
    c.hi = glm::dvec2(-1e300);
    for (glm::dvec2& q : c.corner) {
      const glm::dvec2 d = q - mean;
      q = {ca * d.x + sa * d.y, -sa * d.x + ca * d.y};
      c.lo = glm::min(c.lo, q);
      c.hi = glm::max(c.hi, q);
    }
    if (c.hi.y - c.lo.y > c.hi.x - c.lo.x) {  // lie flat: shelves like wide boxes
      for (glm::dvec2& q : c.corner) q = {q.y, -q.x};
      c.lo = glm::dvec2(1e300);
      c.hi = glm::dvec2(-1e300);
      for (const glm::dvec2& q : c.corner) {
        c.lo = glm::min(c.lo, q);
        c.hi = glm::max(c.hi, q);
      }
    }
  }
  // Pack by shelves (tallest first) at the largest scale that fits, found by bisection.
  std::vector<size_t> order(charts.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return charts[a].hi.y - charts[a].lo.y > charts[b].hi.y - charts[b].lo.y;
  });
  const double gutter = o.gutter;
  auto pack = [&](double scale, bool commit) {
    double x = 0, y = 0, shelf = 0;
    for (size_t idx : order) {
      Chart& c = charts[idx];
      const double w = (c.hi.x - c.lo.x) * scale + gutter, h = (c.hi.y - c.lo.y) * scale + gutter;
      if (w > res) return false;
      if (x + w > res) {
        x = 0;
        y += shelf;
        shelf = 0;
      }
      if (y + h > res) return false;
      if (commit) c.offset = {x + gutter / 2, y + gutter / 2};
      x += w;
      shelf = std::max(shelf, h);
    }
    return true;
  };
  double total = 0;
  for (size_t t = 0; t < nt; ++t) total += area[t];
  double lo_s = 0, hi_s = res / std::sqrt(std::max(total, 1e-30));  // never more than the area allows
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo_s + hi_s);
    (pack(mid, false) ? lo_s : hi_s) = mid;
  }
  if (!(lo_s > 0) || !pack(lo_s, true))
    return Error::runtime("atlas: " + std::to_string(charts.size()) + " charts do not fit a " +
                          std::to_string(o.resolution) + " square with a gutter of " + std::to_string(o.gutter) +
                          " texels; raise the resolution");
  s = lo_s;
  // Folds: a projected chart covering a texel centre twice. Such charts are grown again with a
  // narrower cone (twice), then split into single triangles, and everything is packed anew.
  std::vector<int32_t> owner(size_t(o.resolution) * size_t(o.resolution), -1);
  std::vector<uint8_t> folded(charts.size(), 0);
  size_t n_folded = 0;
  for (size_t ci = 0; ci < charts.size(); ++ci) {
    const Chart& c = charts[ci];
    for (size_t i = 0; i < c.faces.size(); ++i) {
      glm::dvec2 v[3];
      for (int k = 0; k < 3; ++k) v[k] = (c.corner[3 * i + size_t(k)] - c.lo) * s + c.offset;
      for_each_centre(v, o.resolution, [&](size_t id) {
        if (owner[id] == int32_t(ci) && !folded[ci]) {
          folded[ci] = 1;
          ++n_folded;
        }
        owner[id] = int32_t(ci);
      });
    }
  }
  if (n_folded == 0 || round == 15) break;
  std::vector<Chart> next;
  for (size_t ci = 0; ci < charts.size(); ++ci) {
    if (!folded[ci]) {
      next.push_back(std::move(charts[ci]));
      continue;
    }
    if (round < 2) {
      const double angle = std::acos(std::clamp(charts[ci].cos_max, -1.0, 1.0)) * 0.6;
      grow(charts[ci].faces, std::cos(angle), next);
    } else {
      // Still folded: one chart per triangle, which cannot fold.
      for (uint32_t f : charts[ci].faces) grow({f}, 2.0, next);
    }
  }
  charts = std::move(next);
  }  // rounds
  // Write the UVs, splitting vertices where charts meet.
  Mesh out;
  out.submeshes = mesh.submeshes;
  out.indices.resize(mesh.indices.size());
  for (const Chart& c : charts) {
    std::unordered_map<uint32_t, uint32_t> local;
    for (size_t i = 0; i < c.faces.size(); ++i)
      for (int k = 0; k < 3; ++k) {
        const uint32_t v = mesh.indices[3 * c.faces[i] + size_t(k)];
        auto [it, fresh] = local.try_emplace(v, uint32_t(out.positions.size()));
        if (fresh) {
          out.positions.push_back(mesh.positions[v]);
          out.normals.push_back(mesh.normals[v]);
          const glm::dvec2 q = (c.corner[3 * i + size_t(k)] - c.lo) * s + c.offset;
          out.uvs.push_back(glm::vec2(float(q.x / res), float(1.0 - q.y / res)));
        }
        out.indices[3 * c.faces[i] + size_t(k)] = it->second;
      }
  }
  mesh = std::move(out);
  rep.charts = int(charts.size());
  // Stretch per triangle: 3D area over UV area (in world units), at least 1 for a projection.
  double sum = 0, wsum = 0;
  for (size_t t = 0; t < nt; ++t) {
    if (area[t] <= 0) continue;
    const double uv_world = std::abs(uv_area2(mesh, t)) * 0.5 * res * res / (s * s);
    const double st = uv_world > 0 ? area[t] / uv_world : 1e9;
    rep.max_stretch = std::max(rep.max_stretch, st);
    sum += st * area[t];
    wsum += area[t];
  }
  rep.mean_stretch = wsum > 0 ? sum / wsum : 1;
  rep.utilization = double(rasterize_texels(mesh, o.resolution).fully_covered) / (res * res);
  return rep;
}

}  // namespace lucent::bake
