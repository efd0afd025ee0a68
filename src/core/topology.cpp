#include "core/topology.h"

#include <algorithm>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace lucent {

std::optional<long> Topology::genus() const {
  if (!closed() || !consistently_oriented() || components == 0) return std::nullopt;
  const long twice = 2 * static_cast<long>(components) - euler_characteristic;
  if (twice < 0 || twice % 2 != 0) return std::nullopt;
  return twice / 2;
}

namespace {

struct PositionHash {
  size_t operator()(const glm::vec3& p) const {
    // +0.0f turns -0.0 into 0.0 so that the two hash alike, as they compare equal.
    const float v[3] = {p.x + 0.0f, p.y + 0.0f, p.z + 0.0f};
    uint32_t h[3];
    static_assert(sizeof(h) == sizeof(v));
    __builtin_memcpy(h, v, sizeof(v));
    return (size_t(h[0]) * 73856093u) ^ (size_t(h[1]) * 19349663u) ^ (size_t(h[2]) * 83492791u);
  }
};

}  // namespace

std::vector<uint32_t> weld_positions(const std::vector<glm::vec3>& positions, std::vector<uint32_t>* first) {
  std::vector<uint32_t> weld(positions.size());
  std::unordered_map<glm::vec3, uint32_t, PositionHash> seen;
  seen.reserve(positions.size());
  if (first) first->clear();
  for (size_t i = 0; i < positions.size(); ++i) {
    auto [it, inserted] = seen.try_emplace(positions[i], static_cast<uint32_t>(seen.size()));
    weld[i] = it->second;
    if (inserted && first) first->push_back(static_cast<uint32_t>(i));
  }
  return weld;
}

Topology analyze_topology(const Mesh& mesh, const TopologyOptions& options) {
  Topology topo;
  topo.signed_volume = signed_volume(mesh);

  // Duplicate positions are always counted; welding them is optional.
  std::vector<uint32_t> original;  // welded vertex -> the first mesh vertex welded into it
  const std::vector<uint32_t> welded = weld_positions(mesh.positions, &original);
  topo.duplicate_positions = mesh.positions.size() - original.size();
  std::vector<uint32_t> weld(mesh.positions.size());
  for (size_t i = 0; i < weld.size(); ++i) weld[i] = options.weld_positions ? welded[i] : static_cast<uint32_t>(i);
  const size_t nw = options.weld_positions ? original.size() : mesh.positions.size();
  std::vector<char> used(nw, 0);
  for (uint32_t i : mesh.indices) used[weld[i]] = 1;
  topo.used_vertices = static_cast<size_t>(std::count(used.begin(), used.end(), 1));

  // Directed edges, sorted, give every undirected edge with its uses and directions.
  struct Directed {
    uint64_t key;  // min << 32 | max
    uint32_t tri;
    bool forward;  // stored as (a, b) with a < b
    uint32_t from() const { return forward ? uint32_t(key >> 32) : uint32_t(key & 0xffffffffu); }
    uint32_t to() const { return forward ? uint32_t(key & 0xffffffffu) : uint32_t(key >> 32); }
  };
  const size_t nt = mesh.triangle_count();
  std::vector<Directed> dir;
  dir.reserve(nt * 3);
  for (size_t t = 0; t < nt; ++t) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = weld[mesh.indices[3 * t + k]], b = weld[mesh.indices[3 * t + (k + 1) % 3]];
      if (a == b) continue;  // collapsed by welding: not an edge
      const uint32_t lo = std::min(a, b), hi = std::max(a, b);
      dir.push_back({(uint64_t(lo) << 32) | hi, static_cast<uint32_t>(t), a < b});
    }
  }
  std::sort(dir.begin(), dir.end(), [](const Directed& x, const Directed& y) { return x.key < y.key; });

  UnionFind faces(nt);
  std::vector<Directed> boundary;
  for (size_t i = 0; i < dir.size();) {
    size_t j = i;
    size_t fwd = 0;
    while (j < dir.size() && dir[j].key == dir[i].key) {
      fwd += dir[j].forward ? 1 : 0;
      faces.unite(dir[i].tri, dir[j].tri);
      ++j;
    }
    const size_t uses = j - i;
    ++topo.edges;
    if (uses == 1) boundary.push_back(dir[i]);
    if (uses > 2) ++topo.nonmanifold_edges;
    if (uses == 2 && fwd != 1) ++topo.misoriented_edges;
    i = j;
  }
  topo.boundary_edges = boundary.size();
  for (size_t e = 0; e < boundary.size() && e < 8; ++e) {
    const uint32_t a = boundary[e].from(), b = boundary[e].to();
    topo.boundary_edge_sample.emplace_back(options.weld_positions ? original[a] : a,
                                           options.weld_positions ? original[b] : b);
  }

  // Holes: walk the boundary half-edges in the direction their triangles give them, leaving
  // each vertex by an unused boundary half-edge, until the walk comes back to its start or
  // cannot go on. Each walk is one hole (a loop pinched at a vertex is two). On non-manifold
  // scans the walks end where the boundary does, and each still counts once.
  {
    std::unordered_map<uint32_t, std::vector<uint32_t>> out;  // vertex -> boundary half-edges
    for (uint32_t e = 0; e < boundary.size(); ++e) out[boundary[e].from()].push_back(e);
    std::vector<char> done(boundary.size(), 0);
    for (uint32_t e0 = 0; e0 < boundary.size(); ++e0) {
      if (done[e0]) continue;
      ++topo.boundary_loops;
      const uint32_t start_vertex = boundary[e0].from();
      uint32_t e = e0;
      while (true) {
        done[e] = 1;
        const uint32_t v = boundary[e].to();
        if (v == start_vertex) break;
        auto it = out.find(v);
        if (it == out.end()) break;
        uint32_t next = UINT32_MAX;
        for (uint32_t cand : it->second)
          if (!done[cand]) {
            next = cand;
            break;
          }
        if (next == UINT32_MAX) break;
        e = next;
      }
    }
  }

  size_t roots = 0;
  for (uint32_t t = 0; t < nt; ++t) roots += faces.find(t) == t ? 1 : 0;
  topo.components = roots;
  topo.euler_characteristic =
      static_cast<long>(topo.used_vertices) - static_cast<long>(topo.edges) + static_cast<long>(nt);
  return topo;
}

}  // namespace lucent
