// glTF 2.0 (.gltf, .glb) through tinygltf. tinygltf's types stay in this file.
#include <cmath>
#include <cstring>
#include <string>
#include <fstream>

#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include <tiny_gltf.h>

#include "core/memory.h"
#include "io/mesh_import.h"

namespace lucent {

namespace {

// Raises an Error value through the recursive walk without exceptions in every signature.
struct Reader {
  const tinygltf::Model& model;
  std::string name;
  ImportedMesh out;
  std::optional<Error> error;

  void fail(const std::string& what) {
    if (!error) error = Error::bad_input(name + ": " + what);
  }

  // Reads accessor `index` as `comps` floats per element, undoing normalized integer encodings
  // (KHR_mesh_quantization and plain normalized UVs); integer index accessors go through
  // read_indices instead.
  bool read_floats(int index, int comps, const char* what, std::vector<float>& dst) {
    if (index < 0 || index >= int(model.accessors.size())) {
      fail(std::string("accessor ") + std::to_string(index) + " (" + what + ") does not exist");
      return false;
    }
    const tinygltf::Accessor& acc = model.accessors[size_t(index)];
    const std::string label = "accessor " + std::to_string(index) + " (" + what + ")";
    if (acc.sparse.isSparse) {
      fail(label + " is sparse, which Lucent does not support");
      return false;
    }
    const int ncomp = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
    if (ncomp != comps) {
      fail(label + " has " + std::to_string(ncomp) + " components, expected " + std::to_string(comps));
      return false;
    }
    dst.assign(acc.count * size_t(comps), 0.0f);
    if (acc.bufferView < 0) return true;  // glTF: all zeros
    const uint8_t* base = nullptr;
    size_t stride = 0;
    if (!view_of(acc, label, base, stride)) return false;
    for (size_t i = 0; i < acc.count; ++i) {
      const uint8_t* e = base + i * stride;
      for (int c = 0; c < comps; ++c) {
        float v = 0.0f;
        switch (acc.componentType) {
          case TINYGLTF_COMPONENT_TYPE_FLOAT: std::memcpy(&v, e + 4 * c, 4); break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: v = e[c] * (acc.normalized ? 1.0f / 255.0f : 1.0f); break;
          case TINYGLTF_COMPONENT_TYPE_BYTE: {
            const float s = static_cast<int8_t>(e[c]);
            v = acc.normalized ? std::max(s / 127.0f, -1.0f) : s;
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t u;
            std::memcpy(&u, e + 2 * c, 2);
            v = u * (acc.normalized ? 1.0f / 65535.0f : 1.0f);
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t s;
            std::memcpy(&s, e + 2 * c, 2);
            v = acc.normalized ? std::max(s / 32767.0f, -1.0f) : float(s);
            break;
          }
          default:
            fail(label + " has component type " + std::to_string(acc.componentType) +
                 ", which is not valid for a vertex attribute");
            return false;
        }
        dst[i * size_t(comps) + size_t(c)] = v;
      }
    }
    return true;
  }

  bool read_indices(int index, std::vector<uint32_t>& dst) {
    if (index < 0 || index >= int(model.accessors.size())) {
      fail("accessor " + std::to_string(index) + " (indices) does not exist");
      return false;
    }
    const tinygltf::Accessor& acc = model.accessors[size_t(index)];
    const std::string label = "accessor " + std::to_string(index) + " (indices)";
    if (acc.sparse.isSparse) {
      fail(label + " is sparse, which Lucent does not support");
      return false;
    }
    if (acc.type != TINYGLTF_TYPE_SCALAR) {
      fail(label + " is not a scalar accessor");
      return false;
    }
    const uint8_t* base = nullptr;
    size_t stride = 0;
    if (acc.bufferView < 0) {
      fail(label + " has no buffer view");
      return false;
    }
    if (!view_of(acc, label, base, stride)) return false;
    dst.resize(acc.count);
    for (size_t i = 0; i < acc.count; ++i) {
      const uint8_t* e = base + i * stride;
      switch (acc.componentType) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: dst[i] = e[0]; break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
          uint16_t u;
          std::memcpy(&u, e, 2);
          dst[i] = u;
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: std::memcpy(&dst[i], e, 4); break;
        default:
          fail(label + " has component type " + std::to_string(acc.componentType) +
               "; indices must be unsigned byte, short or int");
          return false;
      }
    }
    return true;
  }

  // The element pointer and stride of an accessor, after checking that it lies in its buffer.
  bool view_of(const tinygltf::Accessor& acc, const std::string& label, const uint8_t*& base, size_t& stride) {
    if (acc.bufferView >= int(model.bufferViews.size())) {
      fail(label + " refers to buffer view " + std::to_string(acc.bufferView) + ", which does not exist");
      return false;
    }
    const tinygltf::BufferView& view = model.bufferViews[size_t(acc.bufferView)];
    if (view.buffer < 0 || view.buffer >= int(model.buffers.size())) {
      fail(label + ": buffer view " + std::to_string(acc.bufferView) + " refers to buffer " +
           std::to_string(view.buffer) + ", which does not exist");
      return false;
    }
    const tinygltf::Buffer& buffer = model.buffers[size_t(view.buffer)];
    const size_t elem = size_t(tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(acc.componentType))) *
                        size_t(tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type)));
    stride = view.byteStride ? view.byteStride : elem;
    const size_t start = view.byteOffset + acc.byteOffset;
    const size_t need = acc.count == 0 ? 0 : start + (acc.count - 1) * stride + elem;
    if (acc.byteOffset + (acc.count ? (acc.count - 1) * stride + elem : 0) > view.byteLength ||
        view.byteOffset + view.byteLength > buffer.data.size() || need > buffer.data.size()) {
      fail(label + " reads past the end of buffer " + std::to_string(view.buffer) + " (" +
           std::to_string(buffer.data.size()) + " bytes; the file may be truncated)");
      return false;
    }
    base = buffer.data.data() + start;
    return true;
  }

  void add_primitive(const tinygltf::Primitive& prim, const glm::mat4& world, const std::string& mesh_name) {
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      ++out.report.skipped_primitives;
      return;
    }
    auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end()) {
      fail("a primitive of mesh '" + mesh_name + "' has no POSITION attribute");
      return;
    }
    std::vector<float> pos, nrm, uv;
    if (!read_floats(pos_it->second, 3, "POSITION", pos)) return;
    const size_t nv = pos.size() / 3;
    if (auto it = prim.attributes.find("NORMAL"); it != prim.attributes.end()) {
      if (!read_floats(it->second, 3, "NORMAL", nrm)) return;
    }
    if (auto it = prim.attributes.find("TEXCOORD_0"); it != prim.attributes.end()) {
      if (!read_floats(it->second, 2, "TEXCOORD_0", uv)) return;
    }
    if ((!nrm.empty() && nrm.size() / 3 != nv) || (!uv.empty() && uv.size() / 2 != nv)) {
      fail("a primitive of mesh '" + mesh_name + "' has attributes of different lengths");
      return;
    }
    std::vector<uint32_t> idx;
    if (prim.indices >= 0) {
      if (!read_indices(prim.indices, idx)) return;
      for (size_t i = 0; i < idx.size(); ++i) {
        if (idx[i] >= nv) {
          fail("accessor " + std::to_string(prim.indices) + " (indices) refers to vertex " +
               std::to_string(idx[i]) + ", but the primitive has " + std::to_string(nv));
          return;
        }
      }
    } else {
      idx.resize(nv);
      for (size_t i = 0; i < nv; ++i) idx[i] = uint32_t(i);
    }

    Mesh& mesh = out.mesh;
    // Attributes missing in one primitive but present in another are filled, not dropped.
    const bool had_normals = !mesh.normals.empty() || mesh.positions.empty();
    const uint32_t base = static_cast<uint32_t>(mesh.positions.size());
    const glm::mat3 nmat = glm::transpose(glm::inverse(glm::mat3(world)));
    for (size_t i = 0; i < nv; ++i) {
      mesh.positions.push_back(glm::vec3(world * glm::vec4(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2], 1.0f)));
    }
    if (!nrm.empty() && had_normals) {
      for (size_t i = 0; i < nv; ++i) mesh.normals.push_back(nmat * glm::vec3(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]));
    } else {
      mesh.normals.clear();  // one primitive without normals: generate them for all
      normals_missing = true;
    }
    if (!uv.empty()) {
      mesh.uvs.resize(base);
      // glTF puts (0, 0) at the image's top-left; Lucent (mesh.h) at its bottom-left.
      for (size_t i = 0; i < nv; ++i) mesh.uvs.push_back(glm::vec2(uv[2 * i], 1.0f - uv[2 * i + 1]));
    } else if (!mesh.uvs.empty()) {
      mesh.uvs.resize(mesh.positions.size());
    }

    Submesh sm{mesh_name, static_cast<uint32_t>(mesh.indices.size()), 0};
    const bool flip = glm::determinant(glm::mat3(world)) < 0.0f;  // mirrored nodes keep CCW fronts
    auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
      if (flip) std::swap(b, c);
      mesh.indices.insert(mesh.indices.end(), {base + a, base + b, base + c});
    };
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (idx.size() % 3 != 0) {
        fail("a triangle-list primitive of mesh '" + mesh_name + "' has " + std::to_string(idx.size()) +
             " indices, not a multiple of 3");
        return;
      }
      for (size_t i = 0; i + 2 < idx.size(); i += 3) tri(idx[i], idx[i + 1], idx[i + 2]);
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (size_t i = 0; i + 2 < idx.size(); ++i) {
        if (i % 2 == 0) tri(idx[i], idx[i + 1], idx[i + 2]);
        else tri(idx[i + 1], idx[i], idx[i + 2]);
      }
    } else {
      for (size_t i = 1; i + 1 < idx.size(); ++i) tri(idx[0], idx[i], idx[i + 1]);
    }
    sm.index_count = static_cast<uint32_t>(mesh.indices.size()) - sm.first_index;
    mesh.submeshes.push_back(std::move(sm));
    out.report.vertices_in_file = out.report.vertices_in_file.value_or(0) + nv;
  }

  void visit(int node_index, const glm::mat4& parent, int depth) {
    if (error) return;
    if (node_index < 0 || node_index >= int(model.nodes.size())) {
      fail("node " + std::to_string(node_index) + " does not exist");
      return;
    }
    if (depth > 256) {
      fail("node " + std::to_string(node_index) + " is nested over 256 deep (a cycle in the node tree?)");
      return;
    }
    const tinygltf::Node& node = model.nodes[size_t(node_index)];
    glm::mat4 local(1.0f);
    if (node.matrix.size() == 16) {
      for (int i = 0; i < 16; ++i) glm::value_ptr(local)[i] = float(node.matrix[size_t(i)]);
    } else {
      glm::mat4 t(1.0f), r(1.0f), s(1.0f);
      if (node.translation.size() == 3)
        t[3] = glm::vec4(float(node.translation[0]), float(node.translation[1]), float(node.translation[2]), 1.0f);
      if (node.rotation.size() == 4)
        r = glm::mat4_cast(glm::quat(float(node.rotation[3]), float(node.rotation[0]), float(node.rotation[1]),
                                     float(node.rotation[2])));
      if (node.scale.size() == 3) {
        s[0][0] = float(node.scale[0]);
        s[1][1] = float(node.scale[1]);
        s[2][2] = float(node.scale[2]);
      }
      local = t * r * s;
    }
    const glm::mat4 world = parent * local;
    if (node.mesh >= 0) {
      if (node.mesh >= int(model.meshes.size())) {
        fail("node " + std::to_string(node_index) + " refers to mesh " + std::to_string(node.mesh) +
             ", which does not exist");
        return;
      }
      const tinygltf::Mesh& m = model.meshes[size_t(node.mesh)];
      const std::string mesh_name = m.name.empty() ? "mesh " + std::to_string(node.mesh) : m.name;
      for (const tinygltf::Primitive& prim : m.primitives) {
        add_primitive(prim, world, mesh_name);
        if (error) return;
      }
    }
    for (int child : node.children) visit(child, world, depth + 1);
  }

  bool normals_missing = false;
};

// tinygltf would decode every image; a mesh import needs none of them.
bool skip_images(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                 void*) {
  return true;
}

// A GLB's 12-byte header: the magic "glTF", version 2 and the whole file's length. Checked before
// tinygltf, whose message for any of these is "Invalid glTF binary".
std::string glb_header_problem(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const std::streamoff size = in.tellg();
  if (size < 0) return "";
  if (size < 12) return "only " + std::to_string(size) + " bytes: shorter than a GLB's 12-byte header";
  in.seekg(0);
  unsigned char h[12];
  in.read(reinterpret_cast<char*>(h), 12);
  if (std::memcmp(h, "glTF", 4) != 0) return "not a GLB: the file does not start with the magic 'glTF'";
  const auto u32 = [&](int at) { return uint32_t(h[at]) | uint32_t(h[at + 1]) << 8 | uint32_t(h[at + 2]) << 16 | uint32_t(h[at + 3]) << 24; };
  if (u32(4) != 2) return "GLB version " + std::to_string(u32(4)) + " (Lucent reads glTF 2.0)";
  if (uint64_t(size) < u32(8))
    return "truncated: the GLB header declares " + std::to_string(u32(8)) + " bytes but the file has " + std::to_string(size);
  return "";
}

}  // namespace

Result<ImportedMesh> read_gltf(const std::filesystem::path& path) {
  const std::string name = path.string();
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skip_images, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const bool binary = path.extension() == ".glb" || path.extension() == ".GLB";
  if (binary)
    if (const std::string problem = glb_header_problem(path); !problem.empty()) return Error::bad_input(name + ": " + problem);
  {
    std::error_code ec;
    const uintmax_t bytes = std::filesystem::file_size(path, ec);
    if (!ec)
      if (Status s = check_memory(name, "importing a " + format_bytes(bytes) + " glTF file", gltf_memory_estimate(bytes)); !s)
        return s.error();
  }
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, name)
                         : loader.LoadASCIIFromFile(&model, &err, &warn, name);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == '\r')) err.pop_back();
    return Error::bad_input(name + ": " + (err.empty() ? std::string("not a valid glTF file") : err));
  }

  Reader reader{model, name, {}, std::nullopt};
  reader.out.report.format = "glTF";
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    const size_t scene = model.defaultScene >= 0 && size_t(model.defaultScene) < model.scenes.size()
                             ? size_t(model.defaultScene) : 0;
    roots = model.scenes[scene].nodes;
  } else {
    // No scene: every node that is nobody's child is a root.
    std::vector<char> is_child(model.nodes.size(), 0);
    for (const tinygltf::Node& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && size_t(c) < is_child.size()) is_child[size_t(c)] = 1;
    for (size_t i = 0; i < model.nodes.size(); ++i)
      if (!is_child[i]) roots.push_back(int(i));
  }
  for (int r : roots) reader.visit(r, glm::mat4(1.0f), 0);
  if (reader.error) return *reader.error;
  if (reader.normals_missing) reader.out.mesh.normals.clear();
  if (reader.out.mesh.indices.empty()) return Error::bad_input(name + ": the file holds no triangles");
  reader.out.report.triangles_in_file = reader.out.mesh.triangle_count();
  return std::move(reader.out);
}

}  // namespace lucent
