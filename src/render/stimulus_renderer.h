// The stimulus renderer: the translucency shader (Ward with reversed diffuse) on the GPU, one
// compiled program per effects variant, cached. Needs a current GL context (EGL offscreen or
// the viewer's window).
#pragma once

#include <algorithm>

#include <map>
#include <optional>
#include <memory>
#include <vector>

#include "core/image.h"
#include "core/mesh.h"
#include "core/result.h"
#include "render/camera.h"
#include "render/lambert_renderer.h"
#include "render/shading.h"

namespace lucent {

class DepthMap;
class GpuMesh;
class GlTexture;
class ShaderProgram;

// The side of the depth map drawn from a directional light (shadows, the translucent path).
inline constexpr int kShadowMapSize = 1024;


struct StimulusScene {
  const Mesh* mesh = nullptr;
  const Image* texture = nullptr;  // sRGB-encoded albedo in [0, 1] (a print texture); optional
  ward::Material material;
  Lighting lighting;
  Camera camera;
  glm::vec3 background{0.0f};      // linear radiance behind the object
  // Translucent mode: the material behind each vertex (mesh units; raytrace/thickness.h) and
  // the medium's attenuation and phase. Without thickness, nothing attenuates.
  const std::vector<float>* thickness = nullptr;
  Translucency translucency;
  // Under the environment: the AO of Eq. 1 at each vertex (1: open). Without it, nothing occludes.
  const std::vector<float>* occlusion = nullptr;
  // The variant is derived from the scene (effects_for); tests and benchmarks may force one.
  std::optional<Effects> effects_override;
  // render()'s samples per pixel: a square number, n x n positions on a regular grid over the
  // pixel, averaged (the box filter of the path tracer's pixels, so that a silhouette pixel shows
  // the object over the part of it the object covers, alpha that fraction); 1: the pixel's centre.
  // Stimulus files and the command line set it ([image] samples, --pixel-samples).
  int pixel_samples = 1;
};

// The side n of pixel_samples' grid: its square root, when it is a square from 1 to kMaxPixelSamples.
inline constexpr int kMaxPixelSamples = 256;
Result<int> pixel_sample_grid(int pixel_samples);

// The depth map's view for a scene: its light onto the mesh's bounding sphere.
LightView scene_light_view(const StimulusScene& scene);

struct RenderOutput {
  Image color;                     // linear radiance, RGBA (alpha 1 on the object, 0 behind it)
  // G-buffer, when asked for: what the C++ twin shades (albedo's alpha: thickness; normal's
  // alpha: the light's depth behind the first surface, from the depth map)
  Image normal, world, albedo;
  Effects effects;
};

class StimulusRenderer {
 public:
  StimulusRenderer();
  ~StimulusRenderer();
  StimulusRenderer(const StimulusRenderer&) = delete;
  StimulusRenderer& operator=(const StimulusRenderer&) = delete;

  // Renders into an offscreen RGBA32F target and reads it back.
  Result<RenderOutput> render(const StimulusScene& scene, RenderSize size, bool with_gbuffer = false);
  // Draws into the currently bound framebuffer (the viewer's window) through the display
  // transform, no read-back.
  Status draw(const StimulusScene& scene, RenderSize size, float exposure_stops = 0.0f);
  // Compiles (or finds in the cache) the program of one variant.
  Status prepare(Effects effects);
  size_t cached_programs() const { return programs_.size(); }
  // The depth map's side in texels (shadows and the translucent mode's path through the object
  // under a lamp); kShadowMapSize unless a bench measures another.
  void set_shadow_map_size(int texels) { shadow_map_size_ = std::clamp(texels, 16, 16384); }
  int shadow_map_size() const { return shadow_map_size_; }
  // Supersampling draws the image once at n times its size and box-filters it on the GPU while
  // that image has at most this many pixels (and n times each side fits GL's 16384); above it,
  // one pass per sample, offset within the pixel, summed on the CPU. The same samples either way.
  void set_supersample_limit(size_t pixels) { supersample_limit_ = pixels; }

 private:
  // jitter: the image's offset in pixels (render()'s samples); depth_pass false: the depth map
  // drawn for this scene by the call before is used as it is.
  Status draw_scene(const StimulusScene& scene, RenderSize size, Effects fx, int display, float exposure,
                    glm::vec2 jitter = glm::vec2(0.0f), bool depth_pass = true);
  Result<const ShaderProgram*> program(Effects fx);

  std::map<uint32_t, std::unique_ptr<ShaderProgram>> programs_;
  std::unique_ptr<GpuMesh> mesh_;
  const Mesh* mesh_key_ = nullptr;
  const std::vector<float>* thickness_key_ = nullptr;
  const std::vector<float>* occlusion_key_ = nullptr;
  glm::vec3 mesh_centre_{0.0f};
  float mesh_radius_ = 1.0f;
  size_t mesh_key_size_ = 0;
  std::unique_ptr<GlTexture> texture_, env_texture_;
  const Image* texture_key_ = nullptr;
  std::shared_ptr<const Environment> env_key_, default_env_;
  std::unique_ptr<DepthMap> shadow_map_;
  int shadow_map_size_ = kShadowMapSize;
  std::unique_ptr<ShaderProgram> depth_program_, box_program_;
  uint32_t empty_vao_ = 0;  // the box filter's full-screen triangle has no attributes
  std::array<float, kAlbedoTable> albedo_{};  // boundary_albedo_table of albedo_key_
  ward::Boundary albedo_key_;
  bool albedo_valid_ = false;
  size_t supersample_limit_ = size_t(1) << 26;  // 64 Mpixel: 1 GiB of RGBA32F
};

// The display transform of Lucent's stimuli: linear radiance times 2^exposure, clamped to [0, 1],
// sRGB-encoded. Alpha is kept.
Image display_transform(const Image& linear, float exposure_stops = 0.0f);
// The same, alpha dropped: the RGB image that PNGs and panels show.
Image display_rgb(const Image& linear_rgba, float exposure_stops = 0.0f);

// The C++ twin over a G-buffer: shades every covered pixel of `gbuffer` as the GPU would.
Image shade_gbuffer(const RenderOutput& gbuffer, const StimulusScene& scene);

}  // namespace lucent
