#include "core/repair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <unordered_map>

#include <glm/geometric.hpp>

namespace lucent {

namespace {

using Tri = std::array<uint32_t, 3>;
constexpr uint32_t kNew = UINT32_MAX;  // a corner the repair made (a hole's fill)

uint64_t edge_key(uint32_t a, uint32_t b) { return a < b ? (uint64_t(a) << 32) | b : (uint64_t(b) << 32) | a; }

double area2(const std::vector<glm::dvec3>& p, const Tri& t) {
  const glm::dvec3 n = glm::cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]);
  return glm::dot(n, n);  // (twice the area) squared
}

// Keeps the faces `keep` says, and each face's source corners with it.
template <class Keep>
size_t keep_faces(std::vector<Tri>& tris, std::vector<Tri>& src, Keep keep) {
  size_t w = 0;
  for (size_t i = 0; i < tris.size(); ++i)
    if (keep(i)) {
      tris[w] = tris[i];
      src[w] = src[i];
      ++w;
    }
  const size_t dropped = tris.size() - w;
  tris.resize(w);
  src.resize(w);
  return dropped;
}

// Drops triangles with a repeated vertex; counts them.
size_t drop_degenerate(std::vector<Tri>& tris, std::vector<Tri>& src) {
  return keep_faces(tris, src, [&](size_t i) {
    const Tri& t = tris[i];
    return !(t[0] == t[1] || t[1] == t[2] || t[0] == t[2]);
  });
}

// The boundary loops: directed boundary edges (a -> b as in their face) chained head to tail.
std::vector<std::vector<uint32_t>> boundary_loops(const std::vector<Tri>& tris) {
  std::unordered_map<uint64_t, int> uses;
  for (const Tri& t : tris)
    for (int k = 0; k < 3; ++k) ++uses[edge_key(t[size_t(k)], t[size_t((k + 1) % 3)])];
  std::unordered_multimap<uint32_t, uint32_t> next;  // a -> b for boundary edges
  for (const Tri& t : tris)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
      if (uses[edge_key(a, b)] == 1) next.emplace(a, b);
    }
  std::vector<std::vector<uint32_t>> loops;
  while (!next.empty()) {
    auto it = next.begin();
    const uint32_t start = it->first;
    std::vector<uint32_t> loop = {start};
    uint32_t at = it->second;
    next.erase(it);
    bool closed = false;
    for (size_t guard = 0; guard < 10000000; ++guard) {
      if (at == start) {
        closed = true;
        break;
      }
      loop.push_back(at);
      auto n = next.find(at);
      if (n == next.end()) break;
      const uint32_t b = n->second;
      next.erase(n);
      at = b;
    }
    if (closed && loop.size() >= 3) loops.push_back(std::move(loop));
  }
  return loops;
}

// Ear clipping of a loop (its vertices in the order the fill's triangles wind) in the plane of
// its Newell normal; false when the projected polygon has no ear left (it crosses itself).
bool ear_clip(const std::vector<glm::dvec3>& p, const std::vector<uint32_t>& loop,
              const std::unordered_map<uint64_t, int>& edges, std::vector<Tri>& out) {
  const size_t n = loop.size();
  glm::dvec3 normal(0.0);
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec3 &a = p[loop[i]], &b = p[loop[(i + 1) % n]];
    normal += glm::dvec3((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
  }
  const double len = glm::length(normal);
  if (!(len > 0)) return false;
  normal /= len;
  const glm::dvec3 u = glm::normalize(std::abs(normal.x) < 0.9 ? glm::cross(normal, glm::dvec3(1, 0, 0))
                                                               : glm::cross(normal, glm::dvec3(0, 1, 0)));
  const glm::dvec3 v = glm::cross(normal, u);
  std::vector<glm::dvec2> q(n);
  for (size_t i = 0; i < n; ++i) q[i] = {glm::dot(p[loop[i]], u), glm::dot(p[loop[i]], v)};
  std::vector<size_t> idx(n);
  std::iota(idx.begin(), idx.end(), size_t(0));
  auto cross2 = [](glm::dvec2 a, glm::dvec2 b, glm::dvec2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); };
  // Newell's normal makes the loop counter-clockwise in (u, v).
  std::vector<Tri> tris;
  while (idx.size() > 3) {
    bool clipped = false;
    // The ear with the best (largest smallest) angle first keeps the fill free of slivers.
    double best = -1;
    size_t best_i = 0;
    for (size_t i = 0; i < idx.size(); ++i) {
      const size_t ia = idx[(i + idx.size() - 1) % idx.size()], ib = idx[i], ic = idx[(i + 1) % idx.size()];
      if (cross2(q[ia], q[ib], q[ic]) <= 0) continue;  // reflex
      // A diagonal that is already an edge of the mesh would make it non-manifold there.
      if (idx.size() > 3 && edges.count(edge_key(loop[ia], loop[ic]))) continue;
      bool inside = false;
      for (size_t j : idx) {
        if (j == ia || j == ib || j == ic) continue;
        if (cross2(q[ia], q[ib], q[j]) >= 0 && cross2(q[ib], q[ic], q[j]) >= 0 && cross2(q[ic], q[ia], q[j]) >= 0) {
          inside = true;
          break;
        }
      }
      if (inside) continue;
      auto angle = [](glm::dvec2 o, glm::dvec2 a, glm::dvec2 b) {
        const glm::dvec2 x = a - o, y = b - o;
        return std::acos(std::clamp(glm::dot(x, y) / std::max(1e-300, glm::length(x) * glm::length(y)), -1.0, 1.0));
      };
      const double m = std::min({angle(q[ia], q[ib], q[ic]), angle(q[ib], q[ic], q[ia]), angle(q[ic], q[ia], q[ib])});
      if (m > best) best = m, best_i = i, clipped = true;
    }
    if (!clipped) return false;
    const size_t i = best_i;
    tris.push_back({loop[idx[(i + idx.size() - 1) % idx.size()]], loop[idx[i]], loop[idx[(i + 1) % idx.size()]]});
    idx.erase(idx.begin() + std::ptrdiff_t(i));
  }
  tris.push_back({loop[idx[0]], loop[idx[1]], loop[idx[2]]});
  out.insert(out.end(), tris.begin(), tris.end());
  return true;
}

}  // namespace

bool RepairReport::changed() const {
  return welded || unused_removed || degenerate_removed || slivers_collapsed || duplicate_faces_removed ||
         opposite_pairs_removed || pinch_vertices_split || holes_filled || faces_flipped || components_flipped;
}

Result<Mesh> repair_mesh(const Mesh& in, const RepairOptions& o, RepairReport& r) {
  r = RepairReport{};
  r.vertices_in = in.positions.size();
  r.triangles_in = in.triangle_count();
  r.before = analyze_topology(in, {true});
  if (in.triangle_count() == 0) return Error::bad_input("the mesh has no triangles to repair");
  for (const glm::vec3& v : in.positions)
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
      return Error::bad_input("a vertex position is not finite (NaN or infinite); the mesh cannot be repaired");
  std::vector<glm::dvec3> p(in.positions.begin(), in.positions.end());
  const double diag = std::max(1e-30, double(compute_bounds(in).diagonal()));

  // 1. Weld: equal positions, or within the tolerance (a grid of that size, neighbours checked).
  UnionFind uf(p.size());
  {
    const std::vector<uint32_t> exact = weld_positions(in.positions);
    std::vector<uint32_t> first(p.size(), UINT32_MAX);
    for (uint32_t i = 0; i < exact.size(); ++i) {
      if (first[exact[i]] == UINT32_MAX) first[exact[i]] = i;
      else uf.unite(first[exact[i]], i);
    }
    if (o.weld_tolerance > 0) {
      const double cell = o.weld_tolerance * diag;
      std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
      auto key = [&](int64_t x, int64_t y, int64_t z) {
        return (uint64_t(x & 0x1fffff) << 42) | (uint64_t(y & 0x1fffff) << 21) | uint64_t(z & 0x1fffff);
      };
      for (uint32_t i = 0; i < p.size(); ++i) {
        const int64_t cx = int64_t(std::floor(p[i].x / cell)), cy = int64_t(std::floor(p[i].y / cell)),
                      cz = int64_t(std::floor(p[i].z / cell));
        for (int64_t dx = -1; dx <= 1; ++dx)
          for (int64_t dy = -1; dy <= 1; ++dy)
            for (int64_t dz = -1; dz <= 1; ++dz) {
              auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
              if (it == grid.end()) continue;
              for (uint32_t j : it->second)
                if (glm::length(p[i] - p[j]) <= cell) uf.unite(i, j);
            }
        grid[key(cx, cy, cz)].push_back(i);
      }
    }
  }
  // Each face's vertices, and its corners' source (the input's vertex, for its UV): the repair
  // carries the corners' UVs through every step; the fill's new corners borrow a neighbour's.
  std::vector<Tri> tris, src;
  tris.reserve(in.triangle_count());
  for (size_t t = 0; t < in.triangle_count(); ++t) tris.push_back({in.indices[3 * t], in.indices[3 * t + 1], in.indices[3 * t + 2]});
  src = tris;
  auto apply_union = [&]() {
    for (Tri& t : tris)
      for (uint32_t& v : t) v = uf.find(v);
  };
  apply_union();
  {
    std::vector<bool> used(p.size(), false);
    for (const Tri& t : tris)
      for (uint32_t v : t) used[v] = true;
    size_t roots = 0, merged = 0;
    for (uint32_t i = 0; i < p.size(); ++i) {
      if (uf.find(i) == i) ++roots;
      else if (used[uf.find(i)]) ++merged;
    }
    (void)roots;
    r.welded = merged;
  }
  r.degenerate_removed = drop_degenerate(tris, src);

  // 2. Slivers: the shortest edge of a near-zero-area triangle collapses (its two ends become one,
  //    at their midpoint); the triangle and any other it degenerates go.
  const double sliver2 = std::pow(2.0 * o.sliver_area * diag * diag, 2.0);
  for (int pass = 0; pass < 8; ++pass) {
    size_t collapsed = 0;
    for (const Tri& t : tris) {
      Tri c = {uf.find(t[0]), uf.find(t[1]), uf.find(t[2])};
      if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) continue;
      if (area2(p, c) > sliver2) continue;
      int shortest = 0;
      double best = 1e300;
      for (int k = 0; k < 3; ++k) {
        const double l = glm::length(p[c[size_t(k)]] - p[c[size_t((k + 1) % 3)]]);
        if (l < best) best = l, shortest = k;
      }
      const uint32_t a = c[size_t(shortest)], b = c[size_t((shortest + 1) % 3)];
      const glm::dvec3 mid = 0.5 * (p[a] + p[b]);
      uf.unite(a, b);
      p[uf.find(a)] = mid;
      ++collapsed;
    }
    if (!collapsed) break;
    r.slivers_collapsed += collapsed;
    apply_union();
    r.degenerate_removed += drop_degenerate(tris, src);
  }
  r.degenerate_removed -= std::min(r.degenerate_removed, r.slivers_collapsed);  // the slivers are counted as such

  // 3. Duplicate faces: the same vertex set once; wound both ways, a fin of no thickness: both go.
  {
    std::map<std::array<uint32_t, 3>, std::vector<size_t>> by_set;
    for (size_t i = 0; i < tris.size(); ++i) {
      std::array<uint32_t, 3> s = tris[i];
      std::sort(s.begin(), s.end());
      by_set[s].push_back(i);
    }
    std::vector<bool> drop(tris.size(), false);
    auto winding = [&](const Tri& t) {  // +1 or -1 against the sorted order
      const uint32_t m = std::min({t[0], t[1], t[2]});
      const size_t k = size_t(std::find(t.begin(), t.end(), m) - t.begin());
      return t[(k + 1) % 3] < t[(k + 2) % 3] ? 1 : -1;
    };
    for (const auto& [s, list] : by_set) {
      if (list.size() < 2) continue;
      int plus = 0, minus = 0;
      for (size_t i : list) (winding(tris[i]) > 0 ? plus : minus)++;
      const int pairs = std::min(plus, minus);
      // Opposite pairs cancel; of what is left, one face stays.
      int drop_plus = pairs + std::max(0, plus - pairs - 1), drop_minus = pairs + std::max(0, minus - pairs - 1);
      if (plus - pairs == 0 && minus - pairs == 0) drop_plus = plus, drop_minus = minus;
      r.opposite_pairs_removed += size_t(pairs);
      r.duplicate_faces_removed += size_t(std::max(0, plus - pairs - 1) + std::max(0, minus - pairs - 1));
      for (size_t i : list) {
        int& d = winding(tris[i]) > 0 ? drop_plus : drop_minus;
        if (d > 0) drop[i] = true, --d;
      }
    }
    keep_faces(tris, src, [&](size_t i) { return !drop[i]; });
  }

  // Splitting and filling again while either made something for the other (a fill's edge that
  // pinches, a split that opens a slit), at most three rounds.
  for (int round = 0; round < 3; ++round) {
    const size_t split0 = r.pinch_vertices_split, filled0 = r.holes_filled;
    // 4. Pinch points and non-manifold edges: a vertex whose faces form more than one fan (joined
    //    through its edges) is split, a copy per further fan, each moved into its own fan.
    if (o.split_pinches) {
      // Faces join a fan through a manifold edge only: at a non-manifold edge (sheets that share
      // it) the sheets are different fans at both its ends, so splitting its vertices splits it.
      std::unordered_map<uint64_t, int> edge_uses;
      for (const Tri& t : tris)
        for (int k = 0; k < 3; ++k) ++edge_uses[edge_key(t[size_t(k)], t[size_t((k + 1) % 3)])];
      std::vector<std::vector<size_t>> around(p.size());
      for (size_t i = 0; i < tris.size(); ++i)
        for (uint32_t v : tris[i]) around[v].push_back(i);
      const size_t n0 = p.size();
      for (uint32_t v = 0; v < n0; ++v) {
        const std::vector<size_t>& faces = around[v];
        if (faces.size() < 2) continue;
        // Fans: faces joined when they share an edge at v.
        UnionFind fans(faces.size());
        std::unordered_map<uint32_t, size_t> by_other;  // the other end of an edge at v -> a face
        for (size_t k = 0; k < faces.size(); ++k)
          for (uint32_t w : tris[faces[k]])
            if (w != v && edge_uses[edge_key(v, w)] == 2) {
              auto [it, fresh] = by_other.emplace(w, k);
              if (!fresh) fans.unite(uint32_t(k), uint32_t(it->second));
            }
        std::map<uint32_t, std::vector<size_t>> groups;
        for (size_t k = 0; k < faces.size(); ++k) groups[fans.find(uint32_t(k))].push_back(faces[k]);
        if (groups.size() < 2) continue;
        bool first = true;
        const glm::dvec3 at = p[v];  // each copy moves from where the vertex was
        for (auto& [root, list] : groups) {
          glm::dvec3 centre(0.0);
          for (size_t f : list)
            for (uint32_t w : tris[f]) centre += p[w];
          centre /= double(3 * list.size());
          const glm::dvec3 towards = centre - at;
          const double l = glm::length(towards);
          const glm::dvec3 moved = l > 0 ? at + towards * (std::min(o.pinch_offset * diag, 0.25 * l) / l) : at;
          if (first) {  // the first fan keeps the vertex, moved too so that the sheets part
            first = false;
            p[v] = moved;
            continue;
          }
          const uint32_t copy = uint32_t(p.size());
          p.push_back(moved);
          for (size_t f : list)
            for (uint32_t& w : tris[f])
              if (w == v) w = copy;
          ++r.pinch_vertices_split;
        }
      }
    }

    // 5. Holes up to the size: ear clipping in the hole's plane, a fan about its centroid where the
    //    projected outline crosses itself. The fill winds against the boundary's own edges.
    std::unordered_map<uint64_t, int> edges;
    for (const Tri& t : tris)
      for (int k = 0; k < 3; ++k) ++edges[edge_key(t[size_t(k)], t[size_t((k + 1) % 3)])];
    for (const std::vector<uint32_t>& loop : boundary_loops(tris)) {
      if (loop.size() > o.max_hole_edges) {
        ++r.holes_left;
        r.largest_hole_left = std::max(r.largest_hole_left, loop.size());
        continue;
      }
      const std::vector<uint32_t> rev(loop.rbegin(), loop.rend());
      std::vector<Tri> fill;
      if (!ear_clip(p, rev, edges, fill)) {
        fill.clear();
        glm::dvec3 c(0.0);
        for (uint32_t v : rev) c += p[v];
        c /= double(rev.size());
        const uint32_t centre = uint32_t(p.size());
        p.push_back(c);
        ++r.hole_vertices_added;
        for (size_t i = 0; i < rev.size(); ++i) fill.push_back({rev[i], rev[(i + 1) % rev.size()], centre});
      }
      for (const Tri& t : fill)
        for (int k = 0; k < 3; ++k) ++edges[edge_key(t[size_t(k)], t[size_t((k + 1) % 3)])];
      r.hole_triangles_added += fill.size();
      tris.insert(tris.end(), fill.begin(), fill.end());
      src.insert(src.end(), fill.size(), Tri{kNew, kNew, kNew});
      ++r.holes_filled;
    }
    if (round > 0 && r.pinch_vertices_split == split0 && r.holes_filled == filled0) break;
    Mesh probe;
    for (const glm::dvec3& v : p) probe.positions.push_back(glm::vec3(v));
    for (const Tri& t : tris) probe.indices.insert(probe.indices.end(), t.begin(), t.end());
    const Topology now = analyze_topology(probe);
    if (now.nonmanifold_edges == 0 && now.boundary_edges == 0) break;
    if (r.holes_left) break;
  }

  // 6. Orientation: each face agrees with its neighbours (breadth first over manifold edges); a
  //    closed component wound inward is turned outward.
  if (o.orient) {
    std::unordered_map<uint64_t, std::vector<size_t>> by_edge;
    for (size_t i = 0; i < tris.size(); ++i)
      for (int k = 0; k < 3; ++k) by_edge[edge_key(tris[i][size_t(k)], tris[i][size_t((k + 1) % 3)])].push_back(i);
    std::vector<int> comp(tris.size(), -1);
    int ncomp = 0;
    std::vector<size_t> queue;
    auto has_directed = [](const Tri& t, uint32_t a, uint32_t b) {
      for (int k = 0; k < 3; ++k)
        if (t[size_t(k)] == a && t[size_t((k + 1) % 3)] == b) return true;
      return false;
    };
    for (size_t s = 0; s < tris.size(); ++s) {
      if (comp[s] >= 0) continue;
      comp[s] = ncomp;
      queue = {s};
      for (size_t qi = 0; qi < queue.size(); ++qi) {
        const size_t f = queue[qi];
        for (int k = 0; k < 3; ++k) {
          const uint32_t a = tris[f][size_t(k)], b = tris[f][size_t((k + 1) % 3)];
          const auto& nb = by_edge[edge_key(a, b)];
          if (nb.size() != 2) continue;
          const size_t g = nb[0] == f ? nb[1] : nb[0];
          if (comp[g] >= 0) continue;
          comp[g] = ncomp;
          if (has_directed(tris[g], a, b)) {  // wound the same way along the shared edge: flip it
            std::swap(tris[g][1], tris[g][2]);
            std::swap(src[g][1], src[g][2]);
            ++r.faces_flipped;
          }
          queue.push_back(g);
        }
      }
      ++ncomp;
    }
    // Fewer flips win: if a component flipped more than half its faces, the seed was the odd one.
    std::vector<double> volume(size_t(ncomp), 0.0);
    for (size_t i = 0; i < tris.size(); ++i)
      volume[size_t(comp[i])] += glm::dot(p[tris[i][0]], glm::cross(p[tris[i][1]], p[tris[i][2]])) / 6.0;
    Mesh probe;
    for (const glm::dvec3& v : p) probe.positions.push_back(glm::vec3(v));
    for (const Tri& t : tris) probe.indices.insert(probe.indices.end(), t.begin(), t.end());
    if (analyze_topology(probe).boundary_edges == 0)
      for (int c = 0; c < ncomp; ++c)
        if (volume[size_t(c)] < 0) {
          for (size_t i = 0; i < tris.size(); ++i)
            if (comp[i] == c) std::swap(tris[i][1], tris[i][2]), std::swap(src[i][1], src[i][2]);
          ++r.components_flipped;
        }
  }

  // Unused vertices go (those no face used, not those welded into another); the result numbered
  // in first use.
  {
    std::vector<bool> used(p.size(), false);
    for (const Tri& t : tris)
      for (uint32_t v : t) used[v] = true;
    for (uint32_t i = 0; i < in.positions.size(); ++i)
      if (uf.find(i) == i && !used[i]) ++r.unused_removed;
  }
  Mesh out;
  const bool uvs = o.keep_uvs && in.has_uvs();
  if (uvs) {
    // A corner the repair made takes the UV of a corner of the same vertex elsewhere (a hole's
    // rim), or of the face's other corners (a fill's centre): the patch shows its rim's colour.
    std::vector<uint32_t> some_corner(p.size(), kNew);
    for (size_t i = 0; i < tris.size(); ++i)
      for (int k = 0; k < 3; ++k)
        if (src[i][size_t(k)] != kNew) some_corner[tris[i][size_t(k)]] = src[i][size_t(k)];
    for (size_t i = 0; i < tris.size(); ++i)
      for (int k = 0; k < 3; ++k)
        if (src[i][size_t(k)] == kNew) src[i][size_t(k)] = some_corner[tris[i][size_t(k)]];
    for (size_t i = 0; i < tris.size(); ++i)
      for (int k = 0; k < 3; ++k)
        if (src[i][size_t(k)] == kNew)
          for (int j = 0; j < 3; ++j)
            if (src[i][size_t(j)] != kNew) src[i][size_t(k)] = src[i][size_t(j)];
  }
  std::vector<uint32_t> remap(p.size(), UINT32_MAX);
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> by_corner;  // (vertex, uv source) -> output vertex
  for (size_t i = 0; i < tris.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      uint32_t& v = tris[i][size_t(k)];
      if (uvs) {
        const uint32_t uv_src = src[i][size_t(k)] == kNew ? 0u : src[i][size_t(k)];
        auto [it, fresh] = by_corner.emplace(std::make_pair(v, uv_src), uint32_t(out.positions.size()));
        if (fresh) {
          out.positions.push_back(glm::vec3(p[v]));
          out.uvs.push_back(in.uvs[uv_src]);
        }
        v = it->second;
        continue;
      }
      if (remap[v] == UINT32_MAX) {
        remap[v] = uint32_t(out.positions.size());
        out.positions.push_back(glm::vec3(p[v]));
      }
      v = remap[v];
    }
  for (const Tri& t : tris) out.indices.insert(out.indices.end(), t.begin(), t.end());
  out.submeshes.push_back({"repaired", 0, uint32_t(out.indices.size())});
  r.vertices_out = out.positions.size();
  r.triangles_out = out.triangle_count();
  r.after = analyze_topology(out, {uvs});
  if (in.has_uvs() && !uvs) r.notes.push_back("UVs were dropped (the bake makes its own atlas)");
  if (uvs && r.hole_triangles_added)
    r.notes.push_back("the holes' fill takes the UVs of its rim: each patch prints in its rim's colour");
  if (r.holes_left)
    r.notes.push_back(std::to_string(r.holes_left) + " hole(s) larger than " + std::to_string(o.max_hole_edges) +
                      " edges were left open (the largest " + std::to_string(r.largest_hole_left) + "; raise --max-hole)");
  if (r.after.nonmanifold_edges)
    r.notes.push_back(std::to_string(r.after.nonmanifold_edges) + " non-manifold edges remain (three or more faces on an edge)");
  return out;
}

std::string format_repair_text(const RepairReport& r, const std::string& name) {
  char buf[2048];
  std::snprintf(buf, sizeof buf,
                "Repair of %s: %s\n"
                "  in:  %zu vertices, %zu triangles; %zu boundary edges in %zu holes, %zu non-manifold edges, %zu misoriented\n"
                "  welded %zu vertices, removed %zu unused vertices and %zu degenerate triangles\n"
                "  collapsed %zu slivers, removed %zu duplicate faces and %zu zero-thickness pairs\n"
                "  split %zu pinch points, filled %zu holes (%zu triangles, %zu vertices added), left %zu\n"
                "  flipped %zu faces to agree with their neighbours, %zu inward components\n"
                "  out: %zu vertices, %zu triangles; %zu boundary edges, %zu non-manifold edges, %zu misoriented, %s\n",
                name.c_str(), r.after.watertight() ? "watertight" : "not watertight", r.vertices_in, r.triangles_in,
                r.before.boundary_edges, r.before.boundary_loops, r.before.nonmanifold_edges, r.before.misoriented_edges,
                r.welded, r.unused_removed, r.degenerate_removed, r.slivers_collapsed, r.duplicate_faces_removed,
                r.opposite_pairs_removed, r.pinch_vertices_split, r.holes_filled, r.hole_triangles_added,
                r.hole_vertices_added, r.holes_left, r.faces_flipped, r.components_flipped, r.vertices_out, r.triangles_out,
                r.after.boundary_edges, r.after.nonmanifold_edges, r.after.misoriented_edges,
                r.after.signed_volume > 0 ? "outward" : "inward or open");
  std::string s = buf;
  for (const std::string& n : r.notes) s += "  note: " + n + "\n";
  return s;
}

std::string format_repair_json(const RepairReport& r, const std::string& name) {
  auto esc = [](const std::string& s) {
    std::string o;
    for (char c : s) {
      if (c == '"' || c == '\\') o += '\\';
      if (static_cast<unsigned char>(c) < 0x20) {
        o += ' ';
        continue;
      }
      o += c;
    }
    return o;
  };
  auto topo = [](const Topology& t) {
    char b[256];
    std::snprintf(b, sizeof b,
                  "{\"boundary_edges\": %zu, \"holes\": %zu, \"nonmanifold_edges\": %zu, \"misoriented_edges\": %zu, "
                  "\"components\": %zu, \"signed_volume\": %.17g, \"watertight\": %s}",
                  t.boundary_edges, t.boundary_loops, t.nonmanifold_edges, t.misoriented_edges, t.components, t.signed_volume,
                  t.watertight() ? "true" : "false");
    return std::string(b);
  };
  char buf[1536];
  std::snprintf(buf, sizeof buf,
                "  \"vertices_in\": %zu,\n  \"triangles_in\": %zu,\n  \"welded\": %zu,\n  \"unused_removed\": %zu,\n"
                "  \"degenerate_removed\": %zu,\n  \"slivers_collapsed\": %zu,\n  \"duplicate_faces_removed\": %zu,\n"
                "  \"opposite_pairs_removed\": %zu,\n  \"pinch_vertices_split\": %zu,\n  \"holes_filled\": %zu,\n"
                "  \"hole_triangles_added\": %zu,\n  \"hole_vertices_added\": %zu,\n  \"holes_left\": %zu,\n"
                "  \"largest_hole_left\": %zu,\n  \"faces_flipped\": %zu,\n  \"components_flipped\": %zu,\n"
                "  \"vertices_out\": %zu,\n  \"triangles_out\": %zu,\n",
                r.vertices_in, r.triangles_in, r.welded, r.unused_removed, r.degenerate_removed, r.slivers_collapsed,
                r.duplicate_faces_removed, r.opposite_pairs_removed, r.pinch_vertices_split, r.holes_filled,
                r.hole_triangles_added, r.hole_vertices_added, r.holes_left, r.largest_hole_left, r.faces_flipped,
                r.components_flipped, r.vertices_out, r.triangles_out);
  std::string s = "{\n  \"mesh\": \"" + esc(name) + "\",\n" + buf + "  \"before\": " + topo(r.before) + ",\n  \"after\": " +
                  topo(r.after) + ",\n  \"notes\": [";
  for (size_t i = 0; i < r.notes.size(); ++i) s += std::string(i ? ", " : "") + "\"" + esc(r.notes[i]) + "\"";
  return s + "]\n}\n";
}

}  // namespace lucent
