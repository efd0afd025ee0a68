#include "pathtrace/stimulus_reference.h"

#include "io/image_io.h"
#include "render/environment.h"
#include "render/shading.h"
#include "textures/selection_render.h"

namespace lucent::pathtrace {

Result<Light> booth_light(const LoadedStimulus& stim, const Camera& camera,
                          std::shared_ptr<const textures::EnvironmentSampler>& environment) {
  Light light;
  const float li = stim.spec.material.incident;
  if (stim.spec.lighting == LightingPreset::Diffused) {
    Image img;
    float scale = 1.0f;
    std::string source = "procedural";
    if (stim.spec.environment) {
      Result<Image> r = read_image(*stim.spec.environment);
      if (!r) return r.error();
      img = std::move(r).value();
      source = stim.spec.environment->string();
      scale = stim.environment ? stim.environment->scale : 1.0f;
    } else {
      img = procedural_environment_image();
      scale = make_procedural_environment().scale;
    }
    Result<textures::EnvironmentSampler> es = textures::EnvironmentSampler::make(img, source);
    if (!es) return es.error();
    environment = std::make_shared<textures::EnvironmentSampler>(std::move(es).value());
    light.kind = Light::Kind::Environment;
    light.environment = environment.get();
    light.environment_scale = scale * li;
    return light;
  }
  Lighting l;
  l.preset = stim.spec.lighting;
  l.direction = stim.spec.light_direction;
  light.kind = Light::Kind::Directional;
  light.direction = light_direction(l, camera);
  light.radius_deg = stim.spec.lamp_radius_deg;
  light.irradiance = glm::vec3(3.14159265f * li);
  return light;
}

Result<StimulusReference> make_stimulus_reference(const LoadedStimulus& stim, const Medium& fallback) {
  StimulusReference ref;
  ref.source = stim.spec.name;
  const StimulusScene sc = stim.scene();
  ref.scene.mesh = stim.mesh.get();
  ref.scene.texture = stim.texture ? &*stim.texture : nullptr;
  ref.scene.medium = stim.spec.medium.value_or(fallback);
  ref.scene.camera = sc.camera;
  ref.scene.background = stim.spec.background;
  Result<Light> light = booth_light(stim, sc.camera, ref.environment);
  if (!light) return light.error();
  ref.scene.light = *light;
  ref.options.width = stim.spec.width;
  ref.options.height = stim.spec.height;
  return ref;
}

}  // namespace lucent::pathtrace
