// Topology of a triangle mesh as a person preparing a print needs it: holes, non-manifold edges,
// orientation, components, genus.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "core/mesh.h"

namespace lucent {

struct Topology {
  size_t used_vertices = 0;       // vertices (welded, where asked) that triangles use
  size_t duplicate_positions = 0; // vertices whose position another vertex already has
  size_t edges = 0;               // undirected, on welded vertices
  size_t boundary_edges = 0;      // used by one triangle
  size_t boundary_loops = 0;      // holes: independent cycles of boundary edges
  size_t nonmanifold_edges = 0;   // used by three or more triangles
  size_t misoriented_edges = 0;   // a directed edge used twice: neighbours wound opposite ways
  size_t components = 0;          // connected through shared edges
  long euler_characteristic = 0;  // V - E + F
  double signed_volume = 0.0;
  // The first few boundary edges (up to 8), as the vertex indices of the mesh given: what an
  // error message names.
  std::vector<std::pair<uint32_t, uint32_t>> boundary_edge_sample;

  bool closed() const { return boundary_edges == 0 && nonmanifold_edges == 0; }
  bool consistently_oriented() const { return misoriented_edges == 0; }
  bool watertight() const { return closed() && consistently_oriented() && components == 1; }
  bool inward() const { return closed() && consistently_oriented() && signed_volume < 0.0; }
  // Defined for a closed, oriented mesh: each component contributes 2 - 2g to chi.
  std::optional<long> genus() const;
};

struct TopologyOptions {
  // Weld vertices of exactly equal position first. Right for glTF, which must split vertices at
  // UV and normal seams; wrong for OBJ and PLY, whose indices are the file's own connectivity
  // (scans carry deliberate duplicate positions joined by zero-area triangles).
  bool weld_positions = false;
};

Topology analyze_topology(const Mesh& mesh, const TopologyOptions& options = {});

// Disjoint sets over 0..n-1 with path halving; a set's root is its smallest member.
struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(size_t n) : parent(n) {
    for (size_t i = 0; i < n; ++i) parent[i] = uint32_t(i);
  }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[a < b ? b : a] = a < b ? a : b;
  }
};

// Vertices of exactly equal position (-0 equal to +0) welded: each vertex's welded index, the
// welded vertices numbered in the order their first vertex appears. `first`, when given, gets the
// first vertex of each welded one.
std::vector<uint32_t> weld_positions(const std::vector<glm::vec3>& positions, std::vector<uint32_t>* first = nullptr);

}  // namespace lucent
