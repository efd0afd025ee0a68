// Stimulus files (TOML, in stimuli/): the mesh, texture, material, lighting, camera and image of
// one stimulus. Paths are relative to the file. See stimuli/README.md for every key.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "core/image.h"
#include "core/mesh.h"
#include "core/result.h"
#include "render/medium.h"
#include "render/shading.h"
#include "render/stimulus_renderer.h"

namespace lucent {

struct StimulusSpec {
  std::string name;                            // file stem unless given
  std::optional<std::filesystem::path> mesh;   // empty: the built-in default scene
  std::optional<std::filesystem::path> texture;
  bool flip_inward = true;
  ward::Material material;
  // The translucent mode's own shader parameters ([material] boundary_roughness, back_share): the
  // roughness its boundary is drawn with (unset: the medium's, which the path tracer uses too), and
  // Translucency::back_share. `lucent fit` writes both.
  std::optional<float> boundary_roughness;
  float back_share = 0.5f;
  LightingPreset lighting = LightingPreset::Diffused;
  glm::vec3 light_direction{0.3f, 1.0f, 0.4f};
  std::optional<std::filesystem::path> environment;  // empty: procedural
  float azimuth_deg = 20.0f, elevation_deg = 15.0f, fov_deg = 30.0f, margin = 1.1f;
  glm::vec3 target{0.5f};  // where the camera looks, as a fraction of the bounding box (local views)
  // The local area of a rating's "local" observation ([camera] local_target, a fraction of the
  // bounding box, and local_margin, the local view's margin): a session shows the whole object
  // with this area ringed.
  std::optional<glm::vec3> local_target;
  float local_margin = 0.5f;
  int width = 800, height = 600;
  // The shader's samples per pixel, a square number (StimulusScene::pixel_samples): 16 by default,
  // so that silhouettes and the grazing glints on them are covered as the path tracer covers them.
  int pixel_samples = 16;
  float exposure = 0.0f;
  glm::vec3 background{0.0f};
  // The path-traced reference only (`lucent reference`): what fills the object, and the booth
  // lamp's angular radius. The shader ignores both.
  std::optional<Medium> medium;
  float lamp_radius_deg = 1.0f;
  bool shadows = true;  // a directional booth's shadows on the opaque object (the translucent mode always has them)
  bool occlusion = true;  // the diffused booth: ambient occlusion of the object itself
};

Result<StimulusSpec> load_stimulus(const std::filesystem::path& path);

// The spec as a stimulus file that load_stimulus reads back to the same values (paths written as
// made absolute, so that the file can be written anywhere).
std::string stimulus_to_toml(const StimulusSpec& spec);

// The camera direction (object to eye) of azimuth and elevation: azimuth 0 looks from +z.
glm::vec3 view_direction(float azimuth_deg, float elevation_deg);

}  // namespace lucent

namespace lucent {

// A stimulus with its files loaded: what the renderer needs, owning the data.
struct LoadedStimulus {
  StimulusSpec spec;
  std::shared_ptr<const Mesh> mesh;
  std::optional<Image> texture;
  std::shared_ptr<const Environment> environment;  // empty: procedural

  // The scene to hand to StimulusRenderer (points into this object). The camera frames the
  // mesh's bounding sphere with spec.margin.
  StimulusScene scene() const;

 private:
  mutable const Mesh* radius_of_ = nullptr;  // the mesh radius_ was measured on
  mutable size_t radius_vertices_ = 0;
  mutable const Mesh* thickness_of_ = nullptr;
  mutable std::shared_ptr<const std::vector<float>> thickness_;
  mutable const Mesh* occlusion_of_ = nullptr;
  mutable std::shared_ptr<const std::vector<float>> occlusion_;
  mutable float radius_ = 1.0f;
};

// Loads the mesh (or makes the default scene), the texture and the environment map. A texture
// on a mesh without UVs is refused.
Result<LoadedStimulus> load_stimulus_files(const StimulusSpec& spec);

// Writes a linear RGBA render: .exr as it is (float), anything else through the display transform
// (exposure in stops) as 8-bit sRGB RGB. Atomic.
Status write_stimulus_image(const std::filesystem::path& out, const Image& linear_rgba, float exposure);

// Renders one loaded stimulus with `renderer` (a current GL context is needed) and writes it as
// write_stimulus_image does.
Status render_stimulus_to_file(StimulusRenderer& renderer, const LoadedStimulus& stim,
                               const std::filesystem::path& out, std::optional<Effects> effects = std::nullopt);

}  // namespace lucent
