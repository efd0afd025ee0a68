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
  void set_array(const char* name, const glm::vec3* v, int count) const;
  void set_array(const char* name, const float* v, int count) const;
  uint32_t id() const { return id_; }

 private:
  explicit ShaderProgram(uint32_t id) : id_(id) {}
  uint32_t id_ = 0;
};

// Attribute locations: 0 position, 1 normal, 2 UV0 (zeros when the mesh has none).
class GpuMesh {
 public:
  // `thickness` and `occlusion`, when given, are a float per vertex (attributes 3 and 4; 0 and 1
  // without them).
  explicit GpuMesh(const Mesh& mesh, const std::vector<float>* thickness = nullptr,
                   const std::vector<float>* occlusion = nullptr);
  ~GpuMesh();
  GpuMesh(const GpuMesh&) = delete;
  GpuMesh& operator=(const GpuMesh&) = delete;
  void draw() const;

 private:
  uint32_t vao_ = 0, buffers_[6] = {0, 0, 0, 0, 0, 0};
  int32_t index_count_ = 0;
};

// A texture object: 2D (an albedo image, stored sRGB so that sampling returns linear values)
// or a 2D array of float RGB layers (prefiltered environment maps).
class GlTexture {
 public:
  GlTexture() = default;
  ~GlTexture();
  GlTexture(const GlTexture&) = delete;
  GlTexture& operator=(const GlTexture&) = delete;
  // `srgb_image` holds display-encoded values in [0, 1] (as read from an 8-bit PNG).
  void upload_srgb(const Image& srgb_image);
  void upload_float_layers(int width, int height, const std::vector<const float*>& rgb_layers);
  void bind(int unit) const;
  bool empty() const { return id_ == 0; }

 private:
  uint32_t id_ = 0, target_ = 0;
};

// A square depth texture to draw into from a light (a shadow map), read back in the shader as
// linear depth in [0, 1], bilinearly filtered; outside it reads 1 (nothing in the way).
class DepthMap {
 public:
  explicit DepthMap(int size);
  ~DepthMap();
  DepthMap(const DepthMap&) = delete;
  DepthMap& operator=(const DepthMap&) = delete;
  void bind_for_drawing() const;  // its framebuffer and viewport, depth cleared to 1
  void bind(int unit) const;      // its texture, for sampling
  int size() const { return size_; }

 private:
  int size_;
  uint32_t fbo_ = 0, texture_ = 0;
};

// Colour attachments (RGBA8, or RGBA32F for linear radiance and G-buffers) and 24-bit depth,
// for offscreen drawing and read-back.
class Framebuffer {
 public:
  enum class Format { RGBA8, RGBA32F };
  Framebuffer(int width, int height, Format format = Format::RGBA8, int attachments = 1);
  ~Framebuffer();
  Framebuffer(const Framebuffer&) = delete;
  Framebuffer& operator=(const Framebuffer&) = delete;
  Status check() const;
  void bind() const;
  // An attachment's texture on a texture unit, for a pass that reads it (texelFetch).
  void bind_color(int attachment, int unit) const;
  // Pixels as floats (RGBA8 read as [0, 1]), rows top to bottom, 4 channels.
  Image read_rgba(int attachment = 0) const;
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_, height_;
  Format format_;
  int attachments_;
  uint32_t fbo_ = 0, color_[4] = {0, 0, 0, 0}, depth_ = 0;
};

}  // namespace lucent
