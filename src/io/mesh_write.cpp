#include "io/mesh_write.h"

#include <cstdio>
#include <cstring>
#include <string>

#include "core/atomic_file.h"

namespace lucent {

namespace {

std::string lower_ext(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

Status write_obj(const std::filesystem::path& tmp, const std::filesystem::path& shown, const Mesh& m) {
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return Error::runtime(shown.string() + ": cannot write");
  std::fprintf(f, "# written by Lucent: %zu vertices, %zu triangles\n", m.positions.size(), m.triangle_count());
  for (const glm::vec3& v : m.positions) std::fprintf(f, "v %.9g %.9g %.9g\n", double(v.x), double(v.y), double(v.z));
  const bool uv = m.has_uvs(), vn = m.has_normals();
  if (uv)
    for (const glm::vec2& t : m.uvs) std::fprintf(f, "vt %.9g %.9g\n", double(t.x), double(t.y));
  if (vn)
    for (const glm::vec3& n : m.normals) std::fprintf(f, "vn %.7g %.7g %.7g\n", double(n.x), double(n.y), double(n.z));
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const uint32_t a = m.indices[3 * t] + 1, b = m.indices[3 * t + 1] + 1, c = m.indices[3 * t + 2] + 1;
    if (uv && vn) std::fprintf(f, "f %u/%u/%u %u/%u/%u %u/%u/%u\n", a, a, a, b, b, b, c, c, c);
    else if (uv) std::fprintf(f, "f %u/%u %u/%u %u/%u\n", a, a, b, b, c, c);
    else if (vn) std::fprintf(f, "f %u//%u %u//%u %u//%u\n", a, a, b, b, c, c);
    else std::fprintf(f, "f %u %u %u\n", a, b, c);
  }
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) return Error::runtime(shown.string() + ": a write failed (is the disk full?)");
  return {};
}

Status write_ply(const std::filesystem::path& tmp, const std::filesystem::path& shown, const Mesh& m) {
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return Error::runtime(shown.string() + ": cannot write");
  std::fprintf(f,
               "ply\nformat binary_little_endian 1.0\ncomment written by Lucent\nelement vertex %zu\nproperty float x\n"
               "property float y\nproperty float z\nelement face %zu\nproperty list uchar int vertex_indices\nend_header\n",
               m.positions.size(), m.triangle_count());
  for (const glm::vec3& v : m.positions) {
    const float xyz[3] = {v.x, v.y, v.z};
    std::fwrite(xyz, sizeof xyz, 1, f);
  }
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    unsigned char rec[13];
    rec[0] = 3;
    const int32_t idx[3] = {int32_t(m.indices[3 * t]), int32_t(m.indices[3 * t + 1]), int32_t(m.indices[3 * t + 2])};
    std::memcpy(rec + 1, idx, sizeof idx);
    std::fwrite(rec, sizeof rec, 1, f);
  }
  const bool ok = std::ferror(f) == 0;
  if (std::fclose(f) != 0 || !ok) return Error::runtime(shown.string() + ": a write failed (is the disk full?)");
  return {};
}

}  // namespace

Status write_mesh_file(const std::filesystem::path& path, const Mesh& mesh) {
  const std::string ext = lower_ext(path);
  if (ext != ".obj" && ext != ".ply")
    return Error::bad_input(path.string() + ": the repaired mesh is written as .obj, .ply or .glb");
  return write_atomically(path, [&](const std::filesystem::path& tmp) {
    return ext == ".obj" ? write_obj(tmp, path, mesh) : write_ply(tmp, path, mesh);
  });
}

}  // namespace lucent
