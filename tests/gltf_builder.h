// Builds small glTF 2.0 files for import tests: buffers, views, accessors, meshes and nodes
// written by hand so that each test controls exactly what the file holds.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace lucent::test {

class GltfBuilder {
 public:
  GltfBuilder() {
    j_["asset"] = {{"version", "2.0"}};
    j_["buffers"] = nlohmann::json::array();
    j_["bufferViews"] = nlohmann::json::array();
    j_["accessors"] = nlohmann::json::array();
    j_["meshes"] = nlohmann::json::array();
    j_["nodes"] = nlohmann::json::array();
  }

  // Appends raw bytes (4-byte aligned) and returns a new accessor's index.
  template <class T>
  int accessor(const std::vector<T>& data, int component_type, const char* type, size_t count, bool normalized = false) {
    while (bin_.size() % 4) bin_.push_back(0);
    const size_t offset = bin_.size();
    const size_t bytes = data.size() * sizeof(T);
    bin_.resize(offset + bytes);
    std::memcpy(bin_.data() + offset, data.data(), bytes);
    const int view = int(j_["bufferViews"].size());
    j_["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}});
    nlohmann::json a = {{"bufferView", view}, {"componentType", component_type}, {"type", type}, {"count", count}};
    if (normalized) a["normalized"] = true;
    j_["accessors"].push_back(a);
    return int(j_["accessors"].size()) - 1;
  }
  int positions(const std::vector<float>& xyz) { return accessor(xyz, 5126, "VEC3", xyz.size() / 3); }
  int indices_u16(const std::vector<uint16_t>& idx) { return accessor(idx, 5123, "SCALAR", idx.size()); }
  int indices_u32(const std::vector<uint32_t>& idx) { return accessor(idx, 5125, "SCALAR", idx.size()); }

  // A mesh with one primitive; returns the mesh index.
  int mesh(const nlohmann::json& attributes, int indices = -1, int mode = 4) {
    nlohmann::json prim = {{"attributes", attributes}, {"mode", mode}};
    if (indices >= 0) prim["indices"] = indices;
    j_["meshes"].push_back({{"primitives", nlohmann::json::array({prim})}});
    return int(j_["meshes"].size()) - 1;
  }
  int node(nlohmann::json n) {
    j_["nodes"].push_back(std::move(n));
    return int(j_["nodes"].size()) - 1;
  }
  void scene(const std::vector<int>& roots) {
    j_["scenes"] = nlohmann::json::array({{{"nodes", roots}}});
    j_["scene"] = 0;
  }
  nlohmann::json& json() { return j_; }

  // .gltf with the buffer in a .bin file beside it.
  void write_gltf(const std::filesystem::path& path) {
    const std::string bin_name = path.stem().string() + ".bin";
    j_["buffers"] = nlohmann::json::array({{{"uri", bin_name}, {"byteLength", bin_.size()}}});
    std::ofstream(path) << j_.dump();
    std::ofstream(path.parent_path() / bin_name, std::ios::binary)
        .write(reinterpret_cast<const char*>(bin_.data()), std::streamsize(bin_.size()));
  }

  // .glb: header, JSON chunk, BIN chunk.
  void write_glb(const std::filesystem::path& path) {
    while (bin_.size() % 4) bin_.push_back(0);
    j_["buffers"] = nlohmann::json::array({{{"byteLength", bin_.size()}}});
    std::string js = j_.dump();
    while (js.size() % 4) js.push_back(' ');
    std::vector<uint8_t> out;
    auto u32 = [&](uint32_t v) {
      for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
    };
    u32(0x46546C67);
    u32(2);
    u32(uint32_t(12 + 8 + js.size() + 8 + bin_.size()));
    u32(uint32_t(js.size()));
    u32(0x4E4F534A);
    out.insert(out.end(), js.begin(), js.end());
    u32(uint32_t(bin_.size()));
    u32(0x004E4942);
    out.insert(out.end(), bin_.begin(), bin_.end());
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(out.data()), std::streamsize(out.size()));
  }

 private:
  nlohmann::json j_;
  std::vector<uint8_t> bin_;
};

}  // namespace lucent::test
