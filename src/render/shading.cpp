#include "render/shading.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/exponential.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include <glm/geometric.hpp>

namespace lucent {

const std::vector<LightingPresetInfo>& lighting_presets() {
  static const std::vector<LightingPresetInfo> table = {
      {LightingPreset::Diffused, "diffused", true, true},
      {LightingPreset::Top, "top", false, true},
      {LightingPreset::Front, "front", false, true},
      {LightingPreset::Back, "back", false, true},
      {LightingPreset::Directional, "directional", false, false},
  };
  return table;
}

std::vector<std::string> lighting_preset_names(bool booths_only) {
  std::vector<std::string> names;
  for (const LightingPresetInfo& p : lighting_presets())
    if (!booths_only || p.booth) names.emplace_back(p.name);
  return names;
}

std::string lighting_preset_list() {
  const std::vector<std::string> names = lighting_preset_names();
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) s += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return s;
}

const char* preset_name(LightingPreset p) {
  for (const LightingPresetInfo& info : lighting_presets())
    if (info.preset == p) return info.name;
  return "?";
}

Result<LightingPreset> parse_preset(const std::string& name) {
  for (const LightingPresetInfo& info : lighting_presets())
    if (name == info.name) return info.preset;
  return Error::bad_input("unknown lighting '" + name + "' (" + lighting_preset_list() + ")");
}

glm::vec3 light_direction(const Lighting& lighting, const Camera& camera) {
  const glm::vec3 view = camera.eye - camera.target;
  const float vl = glm::length(view);
  const glm::vec3 to_eye = vl > 0.0f ? view / vl : glm::vec3(0, 0, 1);
  switch (lighting.preset) {
    case LightingPreset::Top: return {0, 1, 0};
    case LightingPreset::Front: return to_eye;
    case LightingPreset::Back: {
      // Behind the object, facing the viewer, raised 30 degrees as a booth lamp is: exactly
      // opposite the eye no visible point would be lit at all.
      glm::vec3 up = camera.up - glm::dot(camera.up, to_eye) * to_eye;
      const float ul = glm::length(up);
      up = ul > 1e-6f ? up / ul : glm::vec3(0, 1, 0);
      return glm::normalize(-0.8660254f * to_eye + 0.5f * up);
    }
    case LightingPreset::Directional: {
      const float l = glm::length(lighting.direction);
      return l > 0.0f && std::isfinite(l) ? lighting.direction / l : glm::vec3(0, 1, 0);
    }
    case LightingPreset::Diffused: return {0, 1, 0};  // unused by the environment variants
  }
  return {0, 1, 0};
}

glm::vec3 view_axis(const Camera& camera) {
  const glm::vec3 view = camera.eye - camera.target;
  const float vl = glm::length(view);
  return vl > 0.0f && std::isfinite(vl) ? view / vl : glm::vec3(0, 0, 1);
}

glm::vec3 observer_side(const glm::vec3& l, const glm::vec3& w) {
  const float d = glm::dot(l, w);
  return d >= 0.0f ? l : l - 2.0f * d * w;
}

std::array<float, kAlbedoTable> boundary_albedo_table(const ward::Boundary& b) {
  std::array<float, kAlbedoTable> t{};
  for (int k = 0; k < kAlbedoTable; ++k)
    t[size_t(k)] = dielectric::reflection_albedo(float(k) / float(kAlbedoTable - 1), b.ior, b.roughness);
  return t;
}

float boundary_albedo_at(const std::array<float, kAlbedoTable>& table, float cos_o) {
  const float x = (std::isfinite(cos_o) ? std::clamp(cos_o, 0.0f, 1.0f) : 1.0f) * float(kAlbedoTable - 1);
  const int i = std::min(int(x), kAlbedoTable - 2);
  const float f = x - float(i);
  return table[size_t(i)] + f * (table[size_t(i + 1)] - table[size_t(i)]);
}

ShadingContext make_shading_context(Effects effects, const Lighting& lighting, const Camera& camera,
                                    const Environment* environment, const Translucency& medium) {
  ShadingContext ctx;
  ctx.effects = effects;
  ctx.light_dir = light_direction(lighting, camera);
  ctx.environment = environment;
  ctx.medium = medium;
  const glm::vec3 w = view_axis(camera);
  ctx.front_light_dir = observer_side(ctx.light_dir, w);
  ctx.back_weight = effects.has(Effects::Environment) ? 1.0f : std::max(0.0f, -glm::dot(ctx.light_dir, w));
  if (environment && effects.has(Effects::Environment) && effects.has(Effects::ReversedDiffuse)) {
    const FoldedEnvironment f = fold_to_observer_side(*environment, w);
    ctx.front_sh = f.irradiance_sh;
    ctx.lights = f.lights;
  }
  if (effects.has(Effects::Environment) && effects.has(Effects::Translucent) && effects.has(Effects::Specular))
    ctx.boundary_albedo = boundary_albedo_table(medium.boundary);
  return ctx;
}

LightView light_view(const glm::vec3& l, const glm::vec3& centre, float radius_in, int map_size) {
  LightView v;
  const float r = std::isfinite(radius_in) && radius_in > 0.0f ? radius_in : 1.0f;
  const glm::vec3 up = std::abs(l.y) > 0.99f ? glm::vec3(0, 0, 1) : glm::vec3(0, 1, 0);
  const glm::vec3 eye = centre + l * (2.0f * r);
  v.near_plane = 0.5f * r;
  v.far_plane = 3.5f * r;
  v.view_proj = glm::ortho(-r, r, -r, r, v.near_plane, v.far_plane) * glm::lookAt(eye, centre, up);
  v.epsilon = 2.0f * (2.0f * r / float(std::max(1, map_size)));
  return v;
}

float shadow_visibility(float light_depth, float epsilon) {
  if (!std::isfinite(light_depth)) return 1.0f;
  const float t = std::clamp((light_depth - epsilon) / std::max(epsilon, 1e-30f), 0.0f, 1.0f);
  return 1.0f - t * t * (3.0f - 2.0f * t);
}

float phase_lobe(float g_in, float cos_theta) {
  const float g = std::isfinite(g_in) ? std::clamp(g_in, -0.95f, 0.95f) : 0.0f;
  const float c = std::clamp(cos_theta, -1.0f, 1.0f);
  const float denom = 1.0f + g * g - 2.0f * g * c;
  return (1.0f - g * g) / (denom * std::sqrt(denom));
}

float transmitted_g(float g_in, float sigma_s, float d) {
  const float g = std::isfinite(g_in) ? std::clamp(g_in, -0.95f, 0.95f) : 0.0f;
  const float events = sigma_s * d;
  if (events == std::numeric_limits<float>::infinity()) return 0.0f;
  const float n = std::isfinite(events) ? std::max(1.0f, events) : 1.0f;
  return std::abs(g) > 0.0f ? g * std::exp((n - 1.0f) * std::log(std::abs(g))) : 0.0f;
}

glm::vec3 transmitted_fraction(const glm::vec3& sigma_tr, const glm::vec3& slab_b, float d) {
  glm::vec3 out;
  for (int c = 0; c < 3; ++c) {
    const float s = std::isfinite(sigma_tr[c]) ? std::max(sigma_tr[c], 0.0f) : 0.0f;
    const float b = std::isfinite(slab_b[c]) ? std::max(slab_b[c], 0.0f) : 0.0f;
    float t;
    if (!(b > 0.0f)) t = std::exp(-s * d);
    else if (s * b < 1e-4f) t = b / (d + b);
    else t = std::exp(-s * d) * (-std::expm1(-2.0f * s * b)) / (-std::expm1(-2.0f * s * (d + b)));
    out[c] = std::isfinite(t) ? std::clamp(t, 0.0f, 1.0f) : 0.0f;
  }
  return out;
}

Effects effects_for(const ward::Material& m, const Lighting& lighting, bool has_texture) {
  Effects e;
  e = e.with(Effects::ReversedDiffuse, m.mode == ward::Mode::Reversed);
  e = e.with(Effects::Translucent, m.mode == ward::Mode::Translucent);
  e = e.with(Effects::Specular, m.rho_s > 0.0f);
  e = e.with(Effects::Texture, has_texture);
  bool environment = false;
  for (const LightingPresetInfo& info : lighting_presets())
    if (info.preset == lighting.preset) environment = info.environment;
  e = e.with(Effects::Environment, environment);
  // Under the environment the object occludes its own light (AO, Eq. 1 of the printing paper):
  // the opaque and the translucent one (measured: nearer the path-traced reference on the four
  // scans with it, README); the reversed mode is the paper's, which has none.
  e = e.with(Effects::Occlusion, environment && lighting.occlusion && m.mode != ward::Mode::Reversed);
  // A directional booth casts shadows on the opaque and translucent object (the translucent mode
  // needs the light's path in any case); the reversed mode is the paper's Eq. 7, which has none.
  e = e.with(Effects::Shadows, !environment && ((lighting.shadows && m.mode == ward::Mode::Opaque) ||
                                                m.mode == ward::Mode::Translucent));
  e = e.with(Effects::Ambient, m.ambient > 0.0f);
  return e;
}

glm::vec3 shade(const ward::Sample& s, const ward::Material& m, const ShadingContext& ctx) {
  const Effects& fx = ctx.effects;
  ward::Material mat = m;
  mat.mode = fx.has(Effects::Translucent)       ? ward::Mode::Translucent
             : fx.has(Effects::ReversedDiffuse) ? ward::Mode::Reversed
                                                : ward::Mode::Opaque;
  ward::Sample sample = s;
  if (!fx.has(Effects::Texture)) sample.albedo = glm::vec3(1.0f);
  ward::Terms t;
  if (fx.has(Effects::Environment) && ctx.environment) {
    const glm::vec3 albedo = mat.base_color * sample.albedo;
    t.colour = albedo;
    t.lights = ctx.lights;
    t.ambient = mat.ambient * mat.rho_d * albedo;
    const float len = glm::length(sample.normal);
    if (len > 1e-20f && std::isfinite(len)) {
      const glm::vec3 n = sample.normal / len;
      constexpr float kInvPi = 0.318309886f;
      t.diffuse = mat.rho_d * albedo * mat.incident * environment_irradiance(*ctx.environment, n) * kInvPi;
      t.front = mat.rho_d * mat.incident * sh_irradiance(ctx.front_sh, n) * kInvPi;
      t.behind = mat.incident * environment_irradiance(*ctx.environment, -n) * kInvPi;  // on the far side
      if (fx.has(Effects::Specular) && glm::dot(n, sample.to_eye) > 0.0f) {
        const glm::vec3 r = 2.0f * glm::dot(n, sample.to_eye) * n - sample.to_eye;
        // Translucent: the medium's boundary, its directional albedo at the view and its roughness.
        const bool tr = mat.mode == ward::Mode::Translucent;
        const float ks = tr ? boundary_albedo_at(ctx.boundary_albedo, glm::dot(n, sample.to_eye)) : mat.rho_s;
        const float a = tr ? dielectric::shading_alpha(ctx.medium.boundary.roughness) : mat.alpha;
        t.specular = ks * mat.incident * environment_prefiltered(*ctx.environment, r, ward::clamp_alpha(a));
      }
    }
  } else {
    t = ward::directional_terms(sample, mat, ctx.light_dir, ctx.front_light_dir, ctx.back_weight, ctx.medium.boundary);
    if (fx.has(Effects::Shadows)) t.visibility = shadow_visibility(sample.light_depth, ctx.shadow_epsilon);
  }
  if (mat.mode == ward::Mode::Translucent) {
    // Light from behind: through the thickness (the diffusion slab in sigma_tr), concentrated towards
    // the lamp by the phase function (light travelling along -l, leaving towards the eye).
    // A directional light with its depth map: the path it takes through the object to the point,
    // and back_share of the diffuse it would give there (the rest scatters back out where it
    // entered); otherwise the thickness behind the point and the light on the far side.
    const bool env = fx.has(Effects::Environment) && ctx.environment;
    const bool path = !env && fx.has(Effects::Shadows);
    const float raw = path ? sample.light_depth : sample.thickness;
    const float d = std::isfinite(raw) ? std::max(raw, 0.0f) : 0.0f;
    if (path) t.behind = glm::vec3(back_share(ctx.medium) * mat.rho_d * mat.incident * (1.0f - t.visibility));
    const glm::vec3 tau = transmitted_fraction(ctx.medium.sigma_tr, ctx.medium.slab_b, d);
    const float p =
        env ? 1.0f : phase_lobe(transmitted_g(ctx.medium.g, ctx.medium.sigma_s, d), glm::dot(-ctx.light_dir, sample.to_eye));
    t.transmit = ctx.back_weight * p * tau;
  }
  if (fx.has(Effects::Occlusion)) {
    const float ao = std::isfinite(sample.occlusion) ? std::clamp(sample.occlusion, 0.0f, 1.0f) : 1.0f;
    t.ambient *= ao;
    if (fx.has(Effects::Environment) && ctx.environment) t.diffuse *= ao;
  }
  return ward::combine(t, mat, fx.has(Effects::Ambient), true, fx.has(Effects::Specular));
}

}  // namespace lucent
