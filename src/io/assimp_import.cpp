// PLY, OBJ and STL through Assimp. Assimp's types stay in this file.
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>
#include <sstream>
#include <set>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include "core/memory.h"
#include "io/detail/obj_reader.h"
#include "io/mesh_import.h"

namespace lucent {

namespace {

glm::mat4 to_glm(const aiMatrix4x4& m) {
  // Assimp is row-major, glm column-major.
  return glm::mat4(m.a1, m.b1, m.c1, m.d1, m.a2, m.b2, m.c2, m.d2, m.a3, m.b3, m.c3, m.d3, m.a4, m.b4,
                   m.c4, m.d4);
}

// What the file itself declares, read before Assimp re-indexes it (Assimp's OBJ reader builds
// vertices from face corners, so unused vertices never reach its scene).
struct Declared {
  std::optional<size_t> vertices, triangles, faces;
  std::string problem;  // a face that refers to a vertex the file does not have
};

// Counts vertices and triangles, and finds the first face corner that refers to a vertex not
// (yet) defined, so that the message can name its line: Assimp's says only "out of range".
Declared scan_obj(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  Declared d;
  size_t v = 0, t = 0, line_no = 0;
  std::string line;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.size() > 1 && line[0] == 'v' && (line[1] == ' ' || line[1] == '\t')) {
      ++v;
    } else if (line.size() > 1 && line[0] == 'f' && (line[1] == ' ' || line[1] == '\t')) {
      size_t corners = 0;
      bool in_token = false;
      for (size_t i = 1; i < line.size(); ++i) {
        const bool space = line[i] == ' ' || line[i] == '\t' || line[i] == '\r';
        if (!space && !in_token) {
          ++corners;
          const long idx = std::strtol(line.c_str() + i, nullptr, 10);  // stops at '/'
          const long resolved = idx < 0 ? long(v) + idx + 1 : idx;
          if (d.problem.empty() && (resolved < 1 || resolved > long(v)))
            d.problem = "line " + std::to_string(line_no) + ": face corner " + std::to_string(corners) +
                        " refers to vertex " + std::to_string(idx) + ", but only " + std::to_string(v) +
                        " vertices are defined before it";
        }
        in_token = !space;
      }
      if (corners >= 3) t += corners - 2;
    }
  }
  d.vertices = v;
  d.triangles = t;
  return d;
}

// The header, line by line, against the PLY grammar: Assimp's reader loops without end on some
// malformed headers, so nothing it does not know as PLY reaches it.
Declared scan_ply(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  Declared d;
  static const std::set<std::string> kTypes = {"char", "uchar", "short", "ushort", "int", "uint", "float", "double",
                                               "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
  auto bad = [&](int n, const std::string& line, const std::string& why) {
    std::string shown;
    for (char c : line.substr(0, 60)) shown += (c >= 32 && c < 127) ? c : '?';
    d.problem = "line " + std::to_string(n) + " ('" + shown + "'): " + why;
    return d;
  };
  std::string line;
  bool ended = false, ascii = false;
  struct Element {
    std::string name;
    size_t count = 0;
    std::vector<bool> is_list;            // the properties in order
    std::vector<std::string> list_names;  // the names of its list properties
  };
  std::vector<Element> elements;
  int n = 0;
  while (n < 1000 && std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::vector<std::string> w;
    for (std::string x; words >> x;) w.push_back(x);
    if (n == 1) {
      if (line != "ply") return bad(n, line, "a PLY file starts with the line 'ply'");
      continue;
    }
    if (w.empty()) return bad(n, line, "an empty line");
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header" && w.size() == 1) {
      ended = true;
      break;
    }
    if (w[0] == "format") {
      if (w.size() != 3 || (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian"))
        return bad(n, line, "expected 'format ascii|binary_little_endian|binary_big_endian VERSION'");
      ascii = w[1] == "ascii";
      continue;
    }
    if (w[0] == "element") {
      if (w.size() != 3 || w[2].find_first_not_of("0123456789") != std::string::npos || w[2].size() > 18)
        return bad(n, line, "expected 'element NAME COUNT'");
      const size_t count = std::stoull(w[2]);
      if (w[1] == "vertex") d.vertices = count;
      if (w[1] == "face") d.faces = count;
      for (const Element& e : elements)
        if (e.name == w[1]) return bad(n, line, "element " + w[1] + " is declared twice");
      elements.push_back({w[1], count, {}, {}});
      continue;
    }
    if (w[0] == "property") {
      const bool list = w.size() == 5 && w[1] == "list" && kTypes.count(w[2]) && kTypes.count(w[3]);
      if (!list && !(w.size() == 3 && kTypes.count(w[1])))
        return bad(n, line, "expected 'property TYPE NAME' or 'property list TYPE TYPE NAME'");
      if (elements.empty()) return bad(n, line, "a property before any element");
      elements.back().is_list.push_back(list);
      if (list) elements.back().list_names.push_back(w[4]);
      continue;
    }
    return bad(n, line, "not a PLY header line");
  }
  if (!ended) {
    d.problem = "no end_header line in the first " + std::to_string(n) + " lines of the PLY header";
    return d;
  }
  // Every vertex and face takes at least a byte: a header that declares more than the file holds
  // is refused before anything is allocated for it (a 10^9-vertex header on a small file).
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && ((d.vertices && *d.vertices > size) || (d.faces && *d.faces > size)))
    d.problem = "the header declares " + std::to_string(d.vertices.value_or(0)) + " vertices and " +
                std::to_string(d.faces.value_or(0)) + " faces, more than the file's " + std::to_string(size) +
                " bytes can hold";
  // An ASCII body, line by line against the header (Assimp aborts the whole process, a failed
  // ai_assert, on some malformed face lists): each line holds its element's properties, a list as
  // its count and that many numbers; a face's list is 3 or more indices of existing vertices.
  for (const Element& e : elements)
    if (d.problem.empty() && e.name == "face" && e.count > 0 &&
        (e.list_names.size() != 1 || (e.list_names[0] != "vertex_indices" && e.list_names[0] != "vertex_index")))
      d.problem = "the face element needs one list property, vertex_indices";
  if (d.problem.empty() && ascii) {
    std::vector<double> v;
    for (const Element& e : elements)
      for (size_t i = 0; i < e.count; ++i) {
        if (!std::getline(in, line)) return bad(n + 1, "", "the file ends at " + e.name + " " + std::to_string(i) + " of " + std::to_string(e.count));
        ++n;
        // Assimp ends a line at a carriage return too, and a word at a NUL: one inside a line
        // would split it there (Assimp then aborts the process). Control characters are refused.
        for (size_t k = 0; k < line.size(); ++k) {
          const unsigned char c = static_cast<unsigned char>(line[k]);
          if (c == '\r' && k + 1 != line.size()) return bad(n, line, "a carriage return inside the line");
          if (c < 0x20 && c != '\t' && c != '\r') return bad(n, line, "a control character inside the line");
        }
        v.clear();
        std::istringstream words(line);
        bool numbers = true;
        for (std::string x; numbers && words >> x;) {
          char* end = nullptr;
          v.push_back(std::strtod(x.c_str(), &end));
          numbers = end != x.c_str() && *end == '\0' && std::isfinite(v.back());
        }
        size_t at = 0;
        bool ok = numbers;
        for (size_t k = 0; ok && k < e.is_list.size(); ++k) {
          if (!e.is_list[k]) {
            ok = at < v.size();
            ++at;
            continue;
          }
          ok = at < v.size() && v[at] >= 0 && v[at] == std::floor(v[at]) && v[at] <= double(v.size());
          if (!ok) break;
          const size_t c = size_t(v[at++]);
          ok = at + c <= v.size() && (e.name != "face" || c >= 3);
          for (size_t j = 0; ok && e.name == "face" && j < c; ++j)
            ok = v[at + j] >= 0 && v[at + j] == std::floor(v[at + j]) && v[at + j] < double(d.vertices.value_or(0));
          at += c;
        }
        if (!ok || at != v.size())
          return bad(n, line, e.name + " " + std::to_string(i) + " does not match the header's properties" +
                                  (e.name == "face" ? " (3 or more indices of existing vertices)" : ""));
      }
  }
  return d;
}

// A binary STL is an 80-byte header, a triangle count and 50 bytes per triangle; one that does not
// start with "solid" (ASCII) and is shorter than its count says is truncated.
Declared scan_stl(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  Declared d;
  const std::streamoff size = in.tellg();
  if (size < 0) return d;
  in.seekg(0);
  char head[84] = {};
  in.read(head, std::min<std::streamoff>(size, 84));
  if (std::string(head, std::min<size_t>(5, size_t(size))) == "solid") return d;  // ASCII (or a binary Assimp sorts out)
  if (size < 84) {
    d.problem = "only " + std::to_string(size) + " bytes: shorter than a binary STL's 84-byte header, and not ASCII (no 'solid')";
    return d;
  }
  uint32_t n = 0;
  std::memcpy(&n, head + 80, 4);
  const uint64_t want = 84 + 50 * uint64_t(n);
  d.triangles = n;
  if (uint64_t(size) < want)
    d.problem = "truncated: the binary STL header declares " + std::to_string(n) + " triangles (" + std::to_string(want) +
                " bytes) but the file has " + std::to_string(size);
  return d;
}

}  // namespace

Result<ImportedMesh> read_with_assimp(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::string ext = path.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));

  ImportedMesh out;
  Declared declared;
  try {
    if (ext == ".obj") declared = scan_obj(path);
    if (ext == ".ply") declared = scan_ply(path);
    if (ext == ".stl") declared = scan_stl(path);
  } catch (const std::exception&) {
    return Error::bad_input(name + ": malformed header (vertex count is not a number)");
  }
  if (!declared.problem.empty()) return Error::bad_input(name + ": " + declared.problem);
  if (ext == ".obj" && declared.triangles == size_t(0))
    return Error::bad_input(name + ": no faces: the file defines " + std::to_string(*declared.vertices) +
                            " vertices and no face ('f') line with three corners or more, so there is no surface");
  if (ext == ".ply" && declared.faces == size_t(0))
    return Error::bad_input(name + ": no faces: the header declares " + std::to_string(declared.vertices.value_or(0)) +
                            " vertices and 0 faces, so there is no surface");
  {
    const uint64_t declared_triangles = std::max<uint64_t>(declared.triangles.value_or(0), declared.faces.value_or(0));
    if (Status s = check_memory(name, "importing " + std::to_string(declared_triangles) + " triangles",
                                import_memory_estimate(declared_triangles));
        !s)
      return s.error();
  }
  out.report.format = ext == ".obj" ? "OBJ" : ext == ".ply" ? "PLY" : "STL";
  out.report.vertices_in_file = declared.vertices;
  out.report.triangles_in_file = declared.triangles;

  if (ext == ".obj") {  // Lucent's own reader (io/obj_import.cpp)
    if (Status s = read_obj(path, out); !s) return s.error();
    return out;
  }

  Assimp::Importer importer;
  // Lines and points are removed at import: a surface cannot use them.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                         aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(path.string(), flags);
  if (!scene || !scene->mRootNode) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "Assimp could not read it";
    if (declared.vertices && declared.faces)
      why += " (the header declares " + std::to_string(*declared.vertices) + " vertices and " +
             std::to_string(*declared.faces) + " faces; a shorter file is truncated)";
    return Error::bad_input(name + ": " + why);
  }

  Mesh& mesh = out.mesh;
  bool all_have_normals = true;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) all_have_normals &= scene->mMeshes[m]->HasNormals();
  size_t triangles = 0;

  // Walk the node tree so that node transforms are applied.
  struct Item {
    const aiNode* node;
    glm::mat4 parent;
  };
  std::vector<Item> stack{{scene->mRootNode, glm::mat4(1.0f)}};
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    const glm::mat4 world = item.parent * to_glm(item.node->mTransformation);
    const glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(world)));
    for (unsigned k = 0; k < item.node->mNumMeshes; ++k) {
      const aiMesh* am = scene->mMeshes[item.node->mMeshes[k]];
      if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) {
        ++out.report.skipped_primitives;
        continue;
      }
      const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
      for (unsigned v = 0; v < am->mNumVertices; ++v) {
        const aiVector3D& p = am->mVertices[v];
        mesh.positions.push_back(glm::vec3(world * glm::vec4(p.x, p.y, p.z, 1.0f)));
        if (all_have_normals) {
          const aiVector3D& n = am->mNormals[v];
          mesh.normals.push_back(normal_matrix * glm::vec3(n.x, n.y, n.z));
        }
      }
      if (am->HasTextureCoords(0)) {
        mesh.uvs.resize(base);  // earlier submeshes without UVs get (0, 0)
        for (unsigned v = 0; v < am->mNumVertices; ++v)
          mesh.uvs.push_back(glm::vec2(am->mTextureCoords[0][v].x, am->mTextureCoords[0][v].y));
      } else if (!mesh.uvs.empty()) {
        mesh.uvs.resize(mesh.positions.size());
      }
      Submesh sm{am->mName.length ? am->mName.C_Str() : item.node->mName.C_Str(),
                 static_cast<uint32_t>(mesh.indices.size()), 0};
      for (unsigned f = 0; f < am->mNumFaces; ++f) {
        const aiFace& face = am->mFaces[f];
        if (face.mNumIndices != 3) continue;
        for (int c = 0; c < 3; ++c) mesh.indices.push_back(base + face.mIndices[c]);
        ++triangles;
      }
      sm.index_count = static_cast<uint32_t>(mesh.indices.size()) - sm.first_index;
      mesh.submeshes.push_back(std::move(sm));
    }
    for (unsigned c = 0; c < item.node->mNumChildren; ++c) stack.push_back({item.node->mChildren[c], world});
  }
  if (!out.report.triangles_in_file) out.report.triangles_in_file = triangles;
  if (!mesh.uvs.empty()) mesh.uvs.resize(mesh.positions.size());
  if (mesh.positions.empty()) return Error::bad_input(name + ": the file holds no triangles");
  return out;
}

}  // namespace lucent
