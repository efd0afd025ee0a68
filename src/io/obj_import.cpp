// Wavefront OBJ, read by Lucent itself: v, vt, vn and f (with v, v/vt, v//vn and v/vt/vn
// corners, negative indices counting back), o and g naming submeshes; l and p counted as skipped
// primitives; materials and everything else ignored. Polygons are fanned from their first
// corner, and corners with the same position, texture coordinate and normal become one vertex
// (as Assimp's JoinIdenticalVertices did when Assimp read OBJ: its reader filled a 16 MB buffer
// for every file, whatever its size).
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "io/detail/obj_reader.h"

namespace lucent {

namespace {

struct CornerKey {
  uint32_t bits[8];
  bool operator==(const CornerKey& o) const { return std::memcmp(bits, o.bits, sizeof bits) == 0; }
};
struct CornerHash {
  size_t operator()(const CornerKey& k) const {
    uint64_t h = 1469598103934665603ull;
    for (uint32_t b : k.bits) h = (h ^ b) * 1099511628211ull;
    return size_t(h);
  }
};

uint32_t bits_of(float f) {
  if (f == 0.0f) f = 0.0f;  // -0 and +0 are one value
  uint32_t b;
  std::memcpy(&b, &f, 4);
  return b;
}

// The whitespace-separated fields of a line.
std::vector<std::string_view> fields(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

bool parse_float(std::string_view s, float& out) {
  const std::string text(s);
  char* end = nullptr;
  out = std::strtof(text.c_str(), &end);
  return end != text.c_str();
}

// An index of a face corner (1-based, or negative counting back from `count`), as 0-based;
// -1 when it is absent; -2 when it is out of range or not a number.
long resolve(std::string_view s, size_t count) {
  if (s.empty()) return -1;
  const std::string text(s);
  char* end = nullptr;
  const long i = std::strtol(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0') return -2;
  const long r = i < 0 ? long(count) + i : i - 1;
  return r >= 0 && r < long(count) ? r : -2;
}

}  // namespace

Status read_obj(const std::filesystem::path& path, ImportedMesh& out) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error::bad_input(name + ": cannot read the file");
  std::vector<glm::vec3> v, vn;
  std::vector<glm::vec2> vt;
  Mesh& mesh = out.mesh;
  std::unordered_map<CornerKey, uint32_t, CornerHash> vertex_of;
  bool every_corner_has_normal = true, any_corner_has_uv = false;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec2> uvs;
  std::string line, group = "defaultobject";
  size_t line_no = 0;
  uint32_t group_start = 0;
  auto close_group = [&] {
    const uint32_t n = uint32_t(mesh.indices.size()) - group_start;
    if (n > 0) mesh.submeshes.push_back({group, group_start, n});
    group_start = uint32_t(mesh.indices.size());
  };
  auto where = [&] { return name + ": line " + std::to_string(line_no) + ": "; };
  std::vector<uint32_t> corners;
  while (std::getline(in, line)) {
    ++line_no;
    const std::vector<std::string_view> f = fields(line);
    if (f.empty() || f[0][0] == '#') continue;
    const std::string_view key = f[0];
    if (key == "v" || key == "vn") {
      glm::vec3 p(0.0f);
      if (f.size() < 4 || !parse_float(f[1], p.x) || !parse_float(f[2], p.y) || !parse_float(f[3], p.z))
        return Error::bad_input(where() + "'" + std::string(key) + "' needs three numbers");
      (key == "v" ? v : vn).push_back(p);
    } else if (key == "vt") {
      glm::vec2 t(0.0f);
      if (f.size() < 2 || !parse_float(f[1], t.x) || (f.size() > 2 && !parse_float(f[2], t.y)))
        return Error::bad_input(where() + "'vt' needs one or two numbers");
      vt.push_back(t);
    } else if (key == "f") {
      corners.clear();
      bool face_normals = true, face_uvs = false;
      for (size_t c = 1; c < f.size(); ++c) {
        const std::string_view token = f[c];
        const size_t s1 = token.find('/');
        const size_t s2 = s1 == std::string_view::npos ? s1 : token.find('/', s1 + 1);
        const long iv = resolve(token.substr(0, s1), v.size());
        const long it = s1 == std::string_view::npos ? -1 : resolve(token.substr(s1 + 1, s2 == std::string_view::npos ? s2 : s2 - s1 - 1), vt.size());
        const long in_ = s2 == std::string_view::npos ? -1 : resolve(token.substr(s2 + 1), vn.size());
        if (iv < 0)
          return Error::bad_input(where() + "face corner " + std::to_string(c) + " refers to vertex " + std::string(token) +
                                  ", but only " + std::to_string(v.size()) + " vertices are defined before it");
        if (it == -2 || in_ == -2)
          return Error::bad_input(where() + "face corner " + std::to_string(c) + " '" + std::string(token) +
                                  "' refers to a texture coordinate or normal that is not defined before it");
        const glm::vec3 p = v[size_t(iv)];
        const glm::vec2 t = it >= 0 ? vt[size_t(it)] : glm::vec2(0.0f);
        const glm::vec3 n = in_ >= 0 ? vn[size_t(in_)] : glm::vec3(0.0f);
        face_normals &= in_ >= 0;
        face_uvs |= it >= 0;
        const CornerKey k{{bits_of(p.x), bits_of(p.y), bits_of(p.z), bits_of(t.x), bits_of(t.y), bits_of(n.x), bits_of(n.y),
                           bits_of(n.z)}};
        auto [at, inserted] = vertex_of.try_emplace(k, uint32_t(mesh.positions.size()));
        if (inserted) {
          mesh.positions.push_back(p);
          uvs.push_back(t);
          normals.push_back(n);
        }
        corners.push_back(at->second);
      }
      if (corners.size() < 3) {
        ++out.report.skipped_primitives;  // a face of one or two corners is a point or a line
        continue;
      }
      every_corner_has_normal &= face_normals;
      any_corner_has_uv |= face_uvs;
      for (size_t c = 1; c + 1 < corners.size(); ++c)
        mesh.indices.insert(mesh.indices.end(), {corners[0], corners[c], corners[c + 1]});
    } else if (key == "l" || key == "p") {
      ++out.report.skipped_primitives;
    } else if (key == "o" || key == "g") {
      close_group();
      group = f.size() > 1 ? std::string(f[1]) : "default";
    }
  }
  close_group();
  if (every_corner_has_normal && !mesh.positions.empty()) mesh.normals = std::move(normals);
  if (any_corner_has_uv) mesh.uvs = std::move(uvs);
  if (mesh.indices.empty()) return Error::bad_input(name + ": the file holds no triangles");
  return {};
}

}  // namespace lucent
