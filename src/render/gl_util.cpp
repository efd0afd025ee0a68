#include "render/gl_util.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/type_ptr.hpp>

#include "render/gl.h"
#include "render/gl_context.h"

namespace lucent {

GlContextInfo query_current_context_info() {
  GlContextInfo info;
  glGetIntegerv(GL_MAJOR_VERSION, &info.major);
  glGetIntegerv(GL_MINOR_VERSION, &info.minor);
  auto str = [](GLenum e) {
    const GLubyte* s = glGetString(e);
    return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
  };
  info.vendor = str(GL_VENDOR);
  info.renderer = str(GL_RENDERER);
  info.version = str(GL_VERSION);
  return info;
}

namespace {
Result<GLuint> compile(const std::string& label, GLenum type, const std::string& src) {
  const GLuint s = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(s, 1, &p, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetShaderiv(s, GL_INFO_LOG_LENGTH, &len);
    std::string log(size_t(std::max(len, 1)), '\0');
    glGetShaderInfoLog(s, len, nullptr, log.data());
    glDeleteShader(s);
    return Error::runtime(label + (type == GL_VERTEX_SHADER ? " vertex" : " fragment") +
                          " shader does not compile: " + log);
  }
  return s;
}
}  // namespace

ShaderProgram::~ShaderProgram() {
  if (id_) glDeleteProgram(id_);
}

ShaderProgram& ShaderProgram::operator=(ShaderProgram&& o) noexcept {
  if (this != &o) {
    if (id_) glDeleteProgram(id_);
    id_ = o.id_;
    o.id_ = 0;
  }
  return *this;
}

Result<ShaderProgram> ShaderProgram::build(const std::string& label, const std::string& vertex_src,
                                           const std::string& fragment_src) {
  Result<GLuint> vs = compile(label, GL_VERTEX_SHADER, vertex_src);
  if (!vs) return vs.error();
  Result<GLuint> fs = compile(label, GL_FRAGMENT_SHADER, fragment_src);
  if (!fs) {
    glDeleteShader(*vs);
    return fs.error();
  }
  const GLuint prog = glCreateProgram();
  glAttachShader(prog, *vs);
  glAttachShader(prog, *fs);
  glLinkProgram(prog);
  glDeleteShader(*vs);
  glDeleteShader(*fs);
  GLint ok = 0;
  glGetProgramiv(prog, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint len = 0;
    glGetProgramiv(prog, GL_INFO_LOG_LENGTH, &len);
    std::string log(size_t(std::max(len, 1)), '\0');
    glGetProgramInfoLog(prog, len, nullptr, log.data());
    glDeleteProgram(prog);
    return Error::runtime(label + " program does not link: " + log);
  }
  return ShaderProgram(prog);
}

void ShaderProgram::use() const { glUseProgram(id_); }
int ShaderProgram::uniform(const char* name) const { return glGetUniformLocation(id_, name); }
void ShaderProgram::set(const char* name, float v) const { glUniform1f(uniform(name), v); }
void ShaderProgram::set(const char* name, int v) const { glUniform1i(uniform(name), v); }
void ShaderProgram::set(const char* name, const glm::vec3& v) const { glUniform3fv(uniform(name), 1, glm::value_ptr(v)); }
void ShaderProgram::set(const char* name, const glm::mat4& m) const {
  glUniformMatrix4fv(uniform(name), 1, GL_FALSE, glm::value_ptr(m));
}

void ShaderProgram::set_array(const char* name, const glm::vec3* v, int count) const {
  glUniform3fv(uniform(name), count, glm::value_ptr(v[0]));
}
void ShaderProgram::set_array(const char* name, const float* v, int count) const {
  glUniform1fv(uniform(name), count, v);
}

GlTexture::~GlTexture() {
  if (id_) glDeleteTextures(1, &id_);
}

void GlTexture::upload_srgb(const Image& img) {
  if (!id_) glGenTextures(1, &id_);
  target_ = GL_TEXTURE_2D;
  std::vector<uint8_t> px(size_t(img.width) * size_t(img.height) * 4, 255);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 4; ++c) {
        const int src_c = img.channels == 1 ? 0 : std::min(c, img.channels - 1);
        const float v = (c == 3 && img.channels < 4) ? 1.0f : img.at(x, y, src_c);
        // Lucent's UVs put (0, 0) at the image's bottom-left (mesh.h) and GL's t = 0 is the
        // first row uploaded, while Image rows run top to bottom: upload the rows reversed.
        px[(size_t(img.height - 1 - y) * size_t(img.width) + size_t(x)) * 4 + size_t(c)] =
            uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
      }
  glBindTexture(GL_TEXTURE_2D, id_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_SRGB8_ALPHA8, img.width, img.height, 0, GL_RGBA, GL_UNSIGNED_BYTE, px.data());
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

void GlTexture::upload_float_layers(int width, int height, const std::vector<const float*>& layers) {
  if (!id_) glGenTextures(1, &id_);
  target_ = GL_TEXTURE_2D_ARRAY;
  glBindTexture(GL_TEXTURE_2D_ARRAY, id_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage3D(GL_TEXTURE_2D_ARRAY, 0, GL_RGB32F, width, height, GLsizei(layers.size()), 0, GL_RGB, GL_FLOAT, nullptr);
  for (size_t i = 0; i < layers.size(); ++i)
    glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, GLint(i), width, height, 1, GL_RGB, GL_FLOAT, layers[i]);
  // Rows go up top (v = 0) first, so t = v directly; u wraps around, v stops at the poles.
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

void GlTexture::bind(int unit) const {
  glActiveTexture(GLenum(GL_TEXTURE0 + unit));
  glBindTexture(target_, id_);
}

GpuMesh::GpuMesh(const Mesh& mesh, const std::vector<float>* thickness, const std::vector<float>* occlusion)
    : index_count_(int32_t(mesh.indices.size())) {
  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glGenBuffers(6, buffers_);
  auto attrib = [&](int slot, GLuint buf, const void* data, size_t bytes, int comps) {
    glBindBuffer(GL_ARRAY_BUFFER, buf);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(bytes), data, GL_STATIC_DRAW);
    glEnableVertexAttribArray(GLuint(slot));
    glVertexAttribPointer(GLuint(slot), comps, GL_FLOAT, GL_FALSE, 0, nullptr);
  };
  attrib(0, buffers_[0], mesh.positions.data(), mesh.positions.size() * sizeof(glm::vec3), 3);
  if (mesh.has_normals()) {
    attrib(1, buffers_[1], mesh.normals.data(), mesh.normals.size() * sizeof(glm::vec3), 3);
  } else {
    glDisableVertexAttribArray(1);
    glVertexAttrib3f(1, 0.0f, 0.0f, 0.0f);  // the shader treats a zero normal as "use the face"
  }
  if (mesh.has_uvs()) {
    attrib(2, buffers_[2], mesh.uvs.data(), mesh.uvs.size() * sizeof(glm::vec2), 2);
  } else {
    glDisableVertexAttribArray(2);
    glVertexAttrib2f(2, 0.0f, 0.0f);
  }
  if (thickness && thickness->size() == mesh.positions.size()) {
    attrib(3, buffers_[4], thickness->data(), thickness->size() * sizeof(float), 1);
  } else {
    glDisableVertexAttribArray(3);
    glVertexAttrib1f(3, 0.0f);
  }
  if (occlusion && occlusion->size() == mesh.positions.size()) {
    attrib(4, buffers_[5], occlusion->data(), occlusion->size() * sizeof(float), 1);
  } else {
    glDisableVertexAttribArray(4);
    glVertexAttrib1f(4, 1.0f);
  }
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers_[3]);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.indices.size() * sizeof(uint32_t)), mesh.indices.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);
}

GpuMesh::~GpuMesh() {
  glDeleteBuffers(6, buffers_);
  glDeleteVertexArrays(1, &vao_);
}

void GpuMesh::draw() const {
  glBindVertexArray(vao_);
  glDrawElements(GL_TRIANGLES, index_count_, GL_UNSIGNED_INT, nullptr);
  glBindVertexArray(0);
}

DepthMap::DepthMap(int size) : size_(size) {
  GLint previous = 0;  // left bound as it was
  glGetIntegerv(GL_FRAMEBUFFER_BINDING, &previous);
  glGenTextures(1, &texture_);
  glBindTexture(GL_TEXTURE_2D, texture_);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT32F, size, size, 0, GL_DEPTH_COMPONENT, GL_FLOAT, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_NONE);
  const float border[4] = {1.0f, 1.0f, 1.0f, 1.0f};
  glTexParameterfv(GL_TEXTURE_2D, GL_TEXTURE_BORDER_COLOR, border);
  glGenFramebuffers(1, &fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, texture_, 0);
  glDrawBuffer(GL_NONE);
  glReadBuffer(GL_NONE);
  glBindFramebuffer(GL_FRAMEBUFFER, GLuint(previous));
}

DepthMap::~DepthMap() {
  glDeleteFramebuffers(1, &fbo_);
  glDeleteTextures(1, &texture_);
}

void DepthMap::bind_for_drawing() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, size_, size_);
  glClearDepth(1.0);
  glClear(GL_DEPTH_BUFFER_BIT);
}

void DepthMap::bind(int unit) const {
  glActiveTexture(GLenum(GL_TEXTURE0 + unit));
  glBindTexture(GL_TEXTURE_2D, texture_);
}

Framebuffer::Framebuffer(int width, int height, Format format, int attachments)
    : width_(width), height_(height), format_(format), attachments_(std::clamp(attachments, 1, 4)) {
  glGenFramebuffers(1, &fbo_);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  // Colour in textures (so that a later pass can read them: StimulusRenderer's supersampling).
  glGenTextures(attachments_, color_);
  GLenum draw[4];
  for (int i = 0; i < attachments_; ++i) {
    glBindTexture(GL_TEXTURE_2D, color_[i]);
    glTexImage2D(GL_TEXTURE_2D, 0, format == Format::RGBA8 ? GL_RGBA8 : GL_RGBA32F, width, height, 0, GL_RGBA,
                 format == Format::RGBA8 ? GL_UNSIGNED_BYTE : GL_FLOAT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GLenum(GL_COLOR_ATTACHMENT0 + i), GL_TEXTURE_2D, color_[i], 0);
    draw[i] = GLenum(GL_COLOR_ATTACHMENT0 + i);
  }
  glBindTexture(GL_TEXTURE_2D, 0);
  glDrawBuffers(attachments_, draw);
  glGenRenderbuffers(1, &depth_);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
}

Framebuffer::~Framebuffer() {
  glDeleteTextures(attachments_, color_);
  glDeleteRenderbuffers(1, &depth_);
  glDeleteFramebuffers(1, &fbo_);
}

Status Framebuffer::check() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  const GLenum s = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (s != GL_FRAMEBUFFER_COMPLETE)
    return Error::runtime("OpenGL: offscreen framebuffer " + std::to_string(width_) + "x" + std::to_string(height_) +
                          " is incomplete (status " + std::to_string(s) + ")");
  return {};
}

void Framebuffer::bind() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
  glViewport(0, 0, width_, height_);
}

void Framebuffer::bind_color(int attachment, int unit) const {
  glActiveTexture(GLenum(GL_TEXTURE0 + unit));
  glBindTexture(GL_TEXTURE_2D, color_[std::clamp(attachment, 0, attachments_ - 1)]);
}

Image Framebuffer::read_rgba(int attachment) const {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
  glReadBuffer(GLenum(GL_COLOR_ATTACHMENT0 + std::clamp(attachment, 0, attachments_ - 1)));
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  Image img(width_, height_, 4);
  const size_t row = size_t(width_) * 4;
  if (format_ == Format::RGBA8) {
    std::vector<uint8_t> raw(row * size_t(height_));
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, raw.data());
    for (int y = 0; y < height_; ++y) {
      const uint8_t* src = raw.data() + size_t(height_ - 1 - y) * row;  // GL is bottom-up
      for (size_t x = 0; x < row; ++x) img.pixels[size_t(y) * row + x] = src[x] / 255.0f;
    }
  } else {
    std::vector<float> raw(row * size_t(height_));
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_FLOAT, raw.data());
    for (int y = 0; y < height_; ++y)
      std::copy_n(raw.data() + size_t(height_ - 1 - y) * row, row, img.pixels.data() + size_t(y) * row);
  }
  return img;
}

}  // namespace lucent
