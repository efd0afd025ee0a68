#include "core/mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

namespace lucent {

float Bounds::diagonal() const { return glm::length(extent()); }

Bounds compute_bounds(const Mesh& mesh) {
  if (mesh.positions.empty()) return {};
  Bounds b{glm::vec3(std::numeric_limits<float>::max()), glm::vec3(-std::numeric_limits<float>::max())};
  for (const glm::vec3& p : mesh.positions) {
    b.lo = glm::min(b.lo, p);
    b.hi = glm::max(b.hi, p);
  }
  return b;
}

double signed_volume(const Mesh& mesh) {
  // Sum in double around the bounding-box centre: scans far from the origin would otherwise lose
  // the small volume in the large cancelling terms.
  const glm::dvec3 c = glm::dvec3(compute_bounds(mesh).centre());
  double v = 0.0;
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const glm::dvec3 a = glm::dvec3(mesh.positions[mesh.indices[t]]) - c;
    const glm::dvec3 b = glm::dvec3(mesh.positions[mesh.indices[t + 1]]) - c;
    const glm::dvec3 d = glm::dvec3(mesh.positions[mesh.indices[t + 2]]) - c;
    v += glm::dot(a, glm::cross(b, d));
  }
  return v / 6.0;
}

void flip_winding(Mesh& mesh) {
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) std::swap(mesh.indices[t + 1], mesh.indices[t + 2]);
  for (glm::vec3& n : mesh.normals) n = -n;
}

void compute_smooth_normals(Mesh& mesh) {
  std::vector<glm::dvec3> acc(mesh.positions.size(), glm::dvec3(0.0));
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const uint32_t i0 = mesh.indices[t], i1 = mesh.indices[t + 1], i2 = mesh.indices[t + 2];
    const glm::dvec3 p0(mesh.positions[i0]), p1(mesh.positions[i1]), p2(mesh.positions[i2]);
    const glm::dvec3 n = glm::cross(p1 - p0, p2 - p0);
    acc[i0] += n;
    acc[i1] += n;
    acc[i2] += n;
  }
  mesh.normals.resize(mesh.positions.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    const double len = glm::length(acc[i]);
    mesh.normals[i] = len > 0.0 && std::isfinite(len) ? glm::vec3(acc[i] / len) : glm::vec3(0, 0, 1);
  }
}

namespace {
bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const glm::vec2& v) { return std::isfinite(v.x) && std::isfinite(v.y); }

template <class V>
Status check_finite(const std::vector<V>& values, const char* what, const std::string& source) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!finite(values[i]))
      return Error::bad_input(source + ": " + what + " of vertex " + std::to_string(i) +
                              " is not a finite number (NaN or infinity)");
  }
  return {};
}
}  // namespace

Status validate_mesh(const Mesh& mesh, const std::string& source) {
  if (mesh.indices.size() % 3 != 0)
    return Error::bad_input(source + ": index count " + std::to_string(mesh.indices.size()) +
                            " is not a multiple of 3");
  if (mesh.indices.empty()) return Error::bad_input(source + ": the file holds no triangles");
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.positions.size())
    return Error::bad_input(source + ": " + std::to_string(mesh.normals.size()) + " normals for " +
                            std::to_string(mesh.positions.size()) + " vertices");
  if (!mesh.uvs.empty() && mesh.uvs.size() != mesh.positions.size())
    return Error::bad_input(source + ": " + std::to_string(mesh.uvs.size()) + " UVs for " +
                            std::to_string(mesh.positions.size()) + " vertices");
  const size_t nv = mesh.positions.size();
  for (size_t i = 0; i < mesh.indices.size(); ++i) {
    if (mesh.indices[i] >= nv)
      return Error::bad_input(source + ": triangle " + std::to_string(i / 3) + " refers to vertex " +
                              std::to_string(mesh.indices[i]) + ", but the mesh has " + std::to_string(nv));
  }
  if (Status s = check_finite(mesh.positions, "the position", source); !s) return s.error();
  if (Status s = check_finite(mesh.normals, "the normal", source); !s) return s.error();
  if (Status s = check_finite(mesh.uvs, "UV0", source); !s) return s.error();
  return {};
}

Result<SanitizeReport> sanitize_mesh(Mesh& mesh, const std::string& source) {
  if (Status s = validate_mesh(mesh, source); !s) return s.error();
  return clean_mesh(mesh, source);
}

Result<SanitizeReport> clean_mesh(Mesh& mesh, const std::string& source) {
  SanitizeReport report;
  const size_t nv = mesh.positions.size();

  // Degenerate: a repeated index, or a cross product that vanishes against the mesh's scale
  // (relative, because scans come in millimetres and in metres).
  const double diag = compute_bounds(mesh).diagonal();
  const double min_cross = 1e-14 * diag * diag;
  std::vector<uint32_t> kept_indices;
  kept_indices.reserve(mesh.indices.size());
  std::vector<Submesh> submeshes = mesh.submeshes;
  if (submeshes.empty()) submeshes.push_back({"mesh", 0, static_cast<uint32_t>(mesh.indices.size())});
  for (Submesh& sm : submeshes) {
    const uint32_t first = static_cast<uint32_t>(kept_indices.size());
    for (uint32_t t = sm.first_index; t + 2 < sm.first_index + sm.index_count; t += 3) {
      const uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
      const glm::dvec3 pa(mesh.positions[a]), pb(mesh.positions[b]), pc(mesh.positions[c]);
      const bool degenerate = a == b || b == c || a == c ||
                              glm::length(glm::cross(pb - pa, pc - pa)) <= min_cross;
      if (degenerate) {
        ++report.degenerate_triangles;
        continue;
      }
      kept_indices.insert(kept_indices.end(), {a, b, c});
    }
    sm.first_index = first;
    sm.index_count = static_cast<uint32_t>(kept_indices.size()) - first;
  }
  std::erase_if(submeshes, [](const Submesh& sm) { return sm.index_count == 0; });
  if (kept_indices.empty())
    return Error::bad_input(source + ": all " + std::to_string(report.degenerate_triangles) +
                            " triangles are degenerate (zero area)");
  mesh.indices = std::move(kept_indices);
  mesh.submeshes = std::move(submeshes);

  // Drop unused vertices, keeping the order of the rest.
  std::vector<uint32_t> remap(nv, UINT32_MAX);
  for (uint32_t i : mesh.indices) remap[i] = 0;
  uint32_t next = 0;
  for (size_t i = 0; i < nv; ++i) {
    if (remap[i] == 0) {
      remap[i] = next;
      mesh.positions[next] = mesh.positions[i];
      if (!mesh.normals.empty()) mesh.normals[next] = mesh.normals[i];
      if (!mesh.uvs.empty()) mesh.uvs[next] = mesh.uvs[i];
      ++next;
    }
  }
  report.unused_vertices = nv - next;
  mesh.positions.resize(next);
  if (!mesh.normals.empty()) mesh.normals.resize(next);
  if (!mesh.uvs.empty()) mesh.uvs.resize(next);
  for (uint32_t& i : mesh.indices) i = remap[i];

  // A zero-length normal in the file would become NaN when a shader normalises it: such vertices
  // get the smooth face normal instead.
  std::vector<glm::vec3> smooth;
  for (size_t i = 0; i < mesh.normals.size(); ++i) {
    glm::vec3& n = mesh.normals[i];
    const float len = glm::length(n);
    if (len > 1e-20f) {
      n /= len;
      continue;
    }
    if (smooth.empty()) {
      Mesh copy{mesh.positions, {}, {}, mesh.indices, {}};
      compute_smooth_normals(copy);
      smooth = std::move(copy.normals);
    }
    n = smooth[i];
    ++report.zero_normals_replaced;
  }
  return report;
}

}  // namespace lucent
