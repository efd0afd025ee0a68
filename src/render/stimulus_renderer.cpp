#include "render/stimulus_renderer.h"

#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "render/gl.h"
#include "render/gl_util.h"
#include "render/shading_glsl.h"

namespace lucent {

StimulusRenderer::StimulusRenderer() = default;
StimulusRenderer::~StimulusRenderer() {
  if (empty_vao_) glDeleteVertexArrays(1, &empty_vao_);
}

Result<const ShaderProgram*> StimulusRenderer::program(Effects fx) {
  auto it = programs_.find(fx.bits);
  if (it != programs_.end()) return it->second.get();
  Result<ShaderProgram> p = ShaderProgram::build("stimulus (" + fx.name() + ")", stimulus_vertex_source(),
                                                 stimulus_fragment_source(fx));
  if (!p) return p.error();
  auto owned = std::make_unique<ShaderProgram>(std::move(p).value());
  const ShaderProgram* raw = owned.get();
  programs_.emplace(fx.bits, std::move(owned));
  return raw;
}

Status StimulusRenderer::prepare(Effects effects) {
  Result<const ShaderProgram*> p = program(effects);
  if (!p) return p.error();
  return {};
}

LightView scene_light_view(const StimulusScene& scene) {
  const Bounds b = compute_bounds(*scene.mesh);
  return light_view(light_direction(scene.lighting, scene.camera), b.centre(), bounding_radius(*scene.mesh, b.centre()),
                    kShadowMapSize);
}

Result<int> pixel_sample_grid(int pixel_samples) {
  for (int n = 1; n * n <= kMaxPixelSamples; ++n)
    if (n * n == pixel_samples) return n;
  return Error::bad_input("pixel samples " + std::to_string(pixel_samples) + " is not a square number from 1 to " +
                          std::to_string(kMaxPixelSamples) + " (1, 4, 9, 16, ...)");
}

Status StimulusRenderer::draw_scene(const StimulusScene& scene, RenderSize size, Effects fx, int display,
                                    float exposure, glm::vec2 jitter, bool depth_pass) {
  if (!scene.mesh) return Error::runtime("stimulus renderer: no mesh");
  Result<const ShaderProgram*> pr = program(fx);
  if (!pr) return pr.error();
  const ShaderProgram& prog = **pr;
  // The shadow map first, into its own framebuffer; then back to the caller's.
  const bool shadows = fx.has(Effects::Shadows) && !fx.has(Effects::Environment);
  LightView lv;
  if (shadows) {
    if (!depth_program_) {
      Result<ShaderProgram> dp = ShaderProgram::build("shadow map", depth_vertex_source(), depth_fragment_source());
      if (!dp) return dp.error();
      depth_program_ = std::make_unique<ShaderProgram>(std::move(dp).value());
    }
    if (!shadow_map_ || shadow_map_->size() != shadow_map_size_) shadow_map_ = std::make_unique<DepthMap>(shadow_map_size_);
  }
  // Re-upload only what changed: the viewer draws the same mesh every frame.
  const std::vector<float>* thickness = fx.has(Effects::Translucent) ? scene.thickness : nullptr;
  const std::vector<float>* occlusion = fx.has(Effects::Occlusion) ? scene.occlusion : nullptr;
  if (!mesh_ || mesh_key_ != scene.mesh || mesh_key_size_ != scene.mesh->indices.size() || thickness_key_ != thickness ||
      occlusion_key_ != occlusion) {
    mesh_ = std::make_unique<GpuMesh>(*scene.mesh, thickness, occlusion);
    mesh_key_ = scene.mesh;
    mesh_key_size_ = scene.mesh->indices.size();
    thickness_key_ = thickness;
    occlusion_key_ = occlusion;
    // The depth map's sphere, measured once per mesh rather than every frame.
    mesh_centre_ = compute_bounds(*scene.mesh).centre();
    mesh_radius_ = bounding_radius(*scene.mesh, mesh_centre_);
  }
  if (shadows && !depth_pass) {
    lv = light_view(light_direction(scene.lighting, scene.camera), mesh_centre_, mesh_radius_, shadow_map_size_);
  } else if (shadows) {
    GLint fbo = 0, viewport[4] = {0, 0, 0, 0};
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &fbo);
    glGetIntegerv(GL_VIEWPORT, viewport);
    lv = light_view(light_direction(scene.lighting, scene.camera), mesh_centre_, mesh_radius_, shadow_map_size_);
    shadow_map_->bind_for_drawing();
    depth_program_->use();
    depth_program_->set("u_view_proj", lv.view_proj);
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    mesh_->draw();
    glBindFramebuffer(GL_FRAMEBUFFER, GLuint(fbo));
    glViewport(viewport[0], viewport[1], viewport[2], viewport[3]);
  }
  prog.use();
  if (shadows) {
    shadow_map_->bind(2);
    prog.set("u_light_depth", 2);
    prog.set("u_light_vp", lv.view_proj);
    prog.set("u_light_range", lv.far_plane - lv.near_plane);
    prog.set("u_shadow_eps", lv.epsilon);
  }
  const float aspect = float(size.width) / float(size.height);
  // A sub-pixel offset moves the image by jitter pixels: a translation in normalised device coordinates.
  const glm::mat4 shift = glm::translate(glm::mat4(1.0f), glm::vec3(2.0f * jitter.x / float(size.width),
                                                                   2.0f * jitter.y / float(size.height), 0.0f));
  prog.set("u_view_proj", shift * scene.camera.projection(aspect) * scene.camera.view());
  prog.set("u_eye", scene.camera.eye);
  const ward::Material& m = scene.material;
  prog.set("u_rho_d", m.rho_d);
  prog.set("u_rho_s", m.rho_s);
  prog.set("u_alpha", m.alpha);
  prog.set("u_absorption", m.absorption);
  prog.set("u_incident", m.incident);
  prog.set("u_ambient", m.ambient);
  prog.set("u_base_color", m.base_color);
  const glm::vec3 light = light_direction(scene.lighting, scene.camera);
  prog.set("u_light_dir", light);
  const glm::vec3 w = view_axis(scene.camera);
  prog.set("u_front_light_dir", observer_side(light, w));
  prog.set("u_sigma_tr", scene.translucency.sigma_tr);
  prog.set("u_g", scene.translucency.g);
  prog.set("u_sigma_s", scene.translucency.sigma_s);
  prog.set("u_ior", dielectric::shading_ior(scene.translucency.boundary.ior));
  prog.set("u_roughness", dielectric::shading_alpha(scene.translucency.boundary.roughness));
  prog.set("u_back_share", back_share(scene.translucency));
  if (fx.has(Effects::Environment) && fx.has(Effects::Translucent) && fx.has(Effects::Specular)) {
    // The albedo table's quadrature once per boundary, not once per frame of the live view.
    const ward::Boundary& b = scene.translucency.boundary;
    if (!albedo_valid_ || albedo_key_.ior != b.ior || albedo_key_.roughness != b.roughness) {
      albedo_ = boundary_albedo_table(b);
      albedo_key_ = b;
      albedo_valid_ = true;
    }
    prog.set_array("u_boundary_albedo", albedo_.data(), kAlbedoTable);
  }
  {
    // The slab's constant factor once per frame (the twin computes the same per pixel).
    glm::vec3 b(0.0f), k(0.0f);
    for (int c = 0; c < 3; ++c) {
      const float sb = scene.translucency.slab_b[c], st = scene.translucency.sigma_tr[c];
      b[c] = std::isfinite(sb) ? std::max(sb, 0.0f) : 0.0f;
      k[c] = -std::expm1(-2.0f * (std::isfinite(st) ? std::max(st, 0.0f) : 0.0f) * b[c]);
    }
    prog.set("u_slab_b", b);
    prog.set("u_slab_k", k);
  }
  prog.set("u_back_weight", fx.has(Effects::Environment) ? 1.0f : std::max(0.0f, -glm::dot(light, w)));
  prog.set("u_display", display);
  prog.set("u_exposure", exposure);
  if (fx.has(Effects::Texture)) {
    if (!scene.texture) return Error::runtime("stimulus renderer: the texture variant needs a texture");
    if (!texture_ || texture_key_ != scene.texture) {
      texture_ = std::make_unique<GlTexture>();
      texture_->upload_srgb(*scene.texture);
      texture_key_ = scene.texture;
    }
    texture_->bind(0);
    prog.set("u_albedo", 0);
  }
  if (fx.has(Effects::Environment)) {
    std::shared_ptr<const Environment> env = scene.lighting.environment;
    if (!env) {
      if (!default_env_) default_env_ = std::make_shared<Environment>(make_procedural_environment());
      env = default_env_;
    }
    if (!env_texture_ || env_key_ != env) {
      env_texture_ = std::make_unique<GlTexture>();
      std::vector<const float*> layers;
      for (const auto& level : env->levels) layers.push_back(&level[0].x);
      env_texture_->upload_float_layers(env->width, env->height, layers);
      env_key_ = env;
    }
    env_texture_->bind(1);
    prog.set("u_prefiltered", 1);
    prog.set_array("u_sh", env->irradiance_sh.data(), 9);
    if (fx.has(Effects::ReversedDiffuse)) {
      const FoldedEnvironment f = fold_to_observer_side(*env, w);
      prog.set_array("u_front_sh", f.irradiance_sh.data(), 9);
      prog.set("u_env_lights", f.lights);
    }
    prog.set_array("u_level_alpha", env->level_alpha.data(), int(env->level_alpha.size()));
    prog.set("u_levels", int(env->level_alpha.size()));
  }
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  mesh_->draw();
  return {};
}

Result<RenderOutput> StimulusRenderer::render(const StimulusScene& scene, RenderSize size, bool with_gbuffer) {
  if (size.width <= 0 || size.height <= 0 || size.width > 16384 || size.height > 16384)
    return Error::bad_input("image size " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                            " is out of range (1 to 16384 on each side)");
  Effects fx = scene.effects_override.value_or(effects_for(scene.material, scene.lighting, scene.texture != nullptr));
  if (with_gbuffer) fx = fx.with(Effects::GBuffer);
  Framebuffer fb(size.width, size.height, Framebuffer::Format::RGBA32F, with_gbuffer ? 4 : 1);
  if (Status s = fb.check(); !s) return s.error();
  fb.bind();
  const float clear_color[4] = {scene.background.r, scene.background.g, scene.background.b, 0.0f};
  const float zero[4] = {0, 0, 0, 0};
  glClearBufferfv(GL_COLOR, 0, clear_color);
  for (int i = 1; i < (with_gbuffer ? 4 : 1); ++i) glClearBufferfv(GL_COLOR, i, zero);
  glClear(GL_DEPTH_BUFFER_BIT);
  // The G-buffer is the pixel centres' (the twin shades those); the colour averages n x n samples
  // at the centres of the pixel's n x n cells: the image at n times the size, box-filtered.
  Result<int> grid = with_gbuffer ? Result<int>(1) : pixel_sample_grid(scene.pixel_samples);
  if (!grid) return grid.error();
  const int n = *grid;
  RenderOutput out;
  out.effects = fx;
  const size_t big_pixels = size_t(size.width) * size_t(n) * size_t(size.height) * size_t(n);
  if (n == 1) {
    if (Status s = draw_scene(scene, size, fx, 0, 1.0f); !s) return s.error();
    glFinish();
    out.color = fb.read_rgba(0);
  } else if (size.width * n <= 16384 && size.height * n <= 16384 && big_pixels <= supersample_limit_) {
    Framebuffer big(size.width * n, size.height * n, Framebuffer::Format::RGBA32F);
    if (Status s = big.check(); !s) return s.error();
    big.bind();
    glClearBufferfv(GL_COLOR, 0, clear_color);
    glClear(GL_DEPTH_BUFFER_BIT);
    if (Status s = draw_scene(scene, {size.width * n, size.height * n}, fx, 0, 1.0f); !s) return s.error();
    if (!box_program_) {
      Result<ShaderProgram> bp = ShaderProgram::build("box filter", box_filter_vertex_source(), box_filter_fragment_source());
      if (!bp) return bp.error();
      box_program_ = std::make_unique<ShaderProgram>(std::move(bp).value());
      glGenVertexArrays(1, &empty_vao_);
    }
    fb.bind();
    glDisable(GL_DEPTH_TEST);
    box_program_->use();
    big.bind_color(0, 0);
    box_program_->set("u_source", 0);
    box_program_->set("u_n", n);
    glBindVertexArray(empty_vao_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glFinish();
    out.color = fb.read_rgba(0);
  } else {
    // Too large for one image: a pass per sample, the image offset by the sample's place in the pixel.
    const float inv = 1.0f / float(n * n);
    for (int k = 0; k < n * n; ++k) {
      const glm::vec2 jitter((float(k % n) + 0.5f) / float(n) - 0.5f, (float(k / n) + 0.5f) / float(n) - 0.5f);
      glClearBufferfv(GL_COLOR, 0, clear_color);
      glClear(GL_DEPTH_BUFFER_BIT);
      if (Status s = draw_scene(scene, size, fx, 0, 1.0f, jitter, k == 0); !s) return s.error();
      const Image pass = fb.read_rgba(0);
      if (k == 0) out.color = Image(pass.width, pass.height, 4, 0.0f);
      for (size_t i = 0; i < pass.pixels.size(); ++i) out.color.pixels[i] += pass.pixels[i] * inv;
    }
  }
  if (with_gbuffer) {
    out.normal = fb.read_rgba(1);
    out.world = fb.read_rgba(2);
    out.albedo = fb.read_rgba(3);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR)
    return Error::runtime("OpenGL error " + std::to_string(e) + " while rendering the stimulus");
  return out;
}

Status StimulusRenderer::draw(const StimulusScene& scene, RenderSize size, float exposure_stops) {
  return draw_scene(scene, size,
                    scene.effects_override.value_or(effects_for(scene.material, scene.lighting, scene.texture != nullptr)),
                    1, std::exp2(exposure_stops));
}

Image display_transform(const Image& linear, float exposure_stops) {
  Image out(linear.width, linear.height, linear.channels);
  const float k = std::exp2(exposure_stops);
  for (size_t i = 0; i < linear.pixels.size(); ++i) {
    const bool alpha = linear.channels == 4 && i % 4 == 3;
    out.pixels[i] = alpha ? linear.pixels[i] : srgb_encode(linear.pixels[i] * k);
  }
  return out;
}

Image display_rgb(const Image& linear_rgba, float exposure_stops) {
  const Image d = display_transform(linear_rgba, exposure_stops);
  Image rgb(d.width, d.height, 3);
  for (size_t i = 0, j = 0; i < d.pixels.size(); ++i)
    if (i % 4 != 3) rgb.pixels[j++] = d.pixels[i];
  return rgb;
}

Image shade_gbuffer(const RenderOutput& g, const StimulusScene& scene) {
  Image out(g.normal.width, g.normal.height, 4, 0.0f);
  std::shared_ptr<const Environment> env = scene.lighting.environment;
  static const Environment procedural = make_procedural_environment();
  ShadingContext ctx =
      make_shading_context(g.effects, scene.lighting, scene.camera, env ? env.get() : &procedural, scene.translucency);
  if (g.effects.has(Effects::Shadows)) ctx.shadow_epsilon = scene_light_view(scene).epsilon;
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      if (g.world.at(x, y, 3) <= 0.0f) {
        for (int c = 0; c < 3; ++c) out.at(x, y, c) = scene.background[c];
        continue;
      }
      const glm::vec3 p(g.world.at(x, y, 0), g.world.at(x, y, 1), g.world.at(x, y, 2));
      ward::Sample s;
      s.normal = {g.normal.at(x, y, 0), g.normal.at(x, y, 1), g.normal.at(x, y, 2)};
      s.to_eye = glm::normalize(scene.camera.eye - p);
      s.albedo = {g.albedo.at(x, y, 0), g.albedo.at(x, y, 1), g.albedo.at(x, y, 2)};
      s.thickness = g.albedo.at(x, y, 3);
      s.light_depth = g.normal.at(x, y, 3);
      s.occlusion = g.world.at(x, y, 3) - 1.0f;
      const glm::vec3 c = shade(s, scene.material, ctx);
      out.at(x, y, 0) = c.r;
      out.at(x, y, 1) = c.g;
      out.at(x, y, 2) = c.b;
      out.at(x, y, 3) = 1.0f;
    }
  return out;
}

}  // namespace lucent
