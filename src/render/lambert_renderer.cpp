#include "render/lambert_renderer.h"

#include "render/shading_glsl.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "render/gl.h"
#include "render/gl_util.h"

namespace lucent {

glm::vec3 lambert_shade(const glm::vec3& n, const LambertParams& p) {
  const float ln = glm::length(n), ll = glm::length(p.light_dir);
  const float cos_theta = ln > 0.0f && ll > 0.0f ? std::max(0.0f, glm::dot(n / ln, p.light_dir / ll)) : 0.0f;
  return p.albedo * (p.ambient + p.light_intensity * cos_theta);
}

namespace {

// The GLSL twin of lambert_shade above and of srgb_encode (core/colour.h).
const char* kVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
uniform mat4 u_view_proj;
out vec3 v_normal;
out vec3 v_world;
void main() {
  v_normal = a_normal;
  v_world = a_position;
  gl_Position = u_view_proj * vec4(a_position, 1.0);
}
)";

const std::string kFragment = std::string("#version 330 core\n") + glsl_srgb_encode() + R"(
in vec3 v_normal;
in vec3 v_world;
uniform vec3 u_albedo;
uniform vec3 u_light_dir;
uniform float u_light_intensity;
uniform float u_ambient;
out vec4 o_color;
void main() {
  vec3 n = v_normal;
  // A vertex without a normal: the face normal from screen-space derivatives.
  if (dot(n, n) < 1e-20) n = cross(dFdx(v_world), dFdy(v_world));
  float ln = length(n), ll = length(u_light_dir);
  float c = (ln > 0.0 && ll > 0.0) ? max(0.0, dot(n / ln, u_light_dir / ll)) : 0.0;
  vec3 lin = u_albedo * (u_ambient + u_light_intensity * c);
  o_color = vec4(srgb_encode(lin.r), srgb_encode(lin.g), srgb_encode(lin.b), 1.0);
}
)";

}  // namespace

Result<Image> render_lambert(const Mesh& mesh, const Camera& camera, const LambertParams& params, RenderSize size) {
  if (size.width <= 0 || size.height <= 0 || size.width > 16384 || size.height > 16384)
    return Error::bad_input("image size " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                            " is out of range (1 to 16384 on each side)");
  Result<ShaderProgram> prog = ShaderProgram::build("Lambert", kVertex, kFragment);
  if (!prog) return prog.error();
  Framebuffer fb(size.width, size.height);
  if (Status s = fb.check(); !s) return s.error();
  fb.bind();
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);  // scans have holes: their insides must still draw
  glClearColor(params.background.r, params.background.g, params.background.b, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  prog->use();
  prog->set("u_view_proj", camera.projection(float(size.width) / float(size.height)) * camera.view());
  prog->set("u_albedo", params.albedo);
  prog->set("u_light_dir", params.light_dir);
  prog->set("u_light_intensity", params.light_intensity);
  prog->set("u_ambient", params.ambient);
  {
    GpuMesh gpu(mesh);
    gpu.draw();
  }
  glFinish();
  Image img = fb.read_rgba();
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR)
    return Error::runtime("OpenGL error " + std::to_string(e) + " while rendering");
  return img;
}

}  // namespace lucent
