// Small RAII pieces over OpenGL objects: shader programs, a mesh on the GPU, an offscreen
// framebuffer. Callers need a current context.
#pragma once

#include <cstdint>
#include <string>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "core/image.h"
#include "core/mesh.h"
#include "core/result.h"

namespace lucent {

class ShaderProgram {
 public:
  ShaderProgram() = default;
  ~ShaderProgram();
  ShaderProgram(ShaderProgram&& o) noexcept : id_(o.id_) { o.id_ = 0; }
  ShaderProgram& operator=(ShaderProgram&& o) noexcept;
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  // Compiles and links; the error carries the driver's log with `label` naming the program.
  static Result<ShaderProgram> build(const std::string& label, const std::string& vertex_src,
                                     const std::string& fragment_src);
  void use() const;
  int uniform(const char* name) const;
  void set(const char* name, float v) const;
  void set(const char* name, int v) const;
  void set(const char* name, const glm::vec3& v) const;
  void set(const char* name, const glm::mat4& m) const;
  uint32_t id() const { return id_; }

 private:
  explicit ShaderProgram(uint32_t id) : id_(id) {}
  uint32_t id_ = 0;
};

// Attribute locations: 0 position, 1 normal, 2 UV0 (zeros when the mesh has none).
class GpuMesh {
 public:
  explicit GpuMesh(const Mesh& mesh);
  ~GpuMesh();
  GpuMesh(const GpuMesh&) = delete;
  GpuMesh& operator=(const GpuMesh&) = delete;
  void draw() const;

 private:
  uint32_t vao_ = 0, buffers_[4] = {0, 0, 0, 0};
  int32_t index_count_ = 0;
};

// RGBA8 colour and 24-bit depth, for offscreen drawing and read-back.
class Framebuffer {
 public:
  Framebuffer(int width, int height);
  ~Framebuffer();
  Framebuffer(const Framebuffer&) = delete;
  Framebuffer& operator=(const Framebuffer&) = delete;
  Status check() const;
  void bind() const;
  // Pixels as floats in [0, 1], rows top to bottom, 4 channels.
  Image read_rgba() const;
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_, height_;
  uint32_t fbo_ = 0, color_ = 0, depth_ = 0;
};

}  // namespace lucent
