// The C++ twin of the stimulus shader: lighting presets, the effects a stimulus needs, and the
// per-pixel shading that shading_glsl.cpp computes on the GPU.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "core/result.h"
#include "render/camera.h"
#include "render/effects.h"
#include "render/environment.h"
#include "render/ward.h"

namespace lucent {

// The booths of the 2023 experiment, plus a free directional light.
enum class LightingPreset { Diffused, Top, Front, Back, Directional };

// The presets in one table, in the order the viewer and the app cycle through them (L).
struct LightingPresetInfo {
  LightingPreset preset;
  const char* name;   // as in stimulus files, sets, protocols and on the command line
  bool environment;   // lit by the HDR environment (else one directional light)
  bool booth;         // one of the 2023 experiment's booths (sets render these)
};
const std::vector<LightingPresetInfo>& lighting_presets();
// The names in table order; booths_only: the four booths.
std::vector<std::string> lighting_preset_names(bool booths_only = false);
// "diffused, top, front, back or directional", for help texts and messages.
std::string lighting_preset_list();

const char* preset_name(LightingPreset p);
Result<LightingPreset> parse_preset(const std::string& name);  // "diffused", "top", ...

struct Lighting {
  LightingPreset preset = LightingPreset::Diffused;
  glm::vec3 direction{0.3f, 1.0f, 0.4f};              // Directional: towards the light, world space
  bool shadows = true;                                // directional light: the object shadows itself
  bool occlusion = true;                              // environment: ambient occlusion of the object itself
  std::shared_ptr<const Environment> environment;     // Diffused; the procedural one when empty
};

// Towards the light: top = +y; front = from the object towards the camera (light at the viewer);
// back = behind the object facing the viewer, 30 degrees above the line of sight.
glm::vec3 light_direction(const Lighting& lighting, const Camera& camera);

// The view axis: unit, from the camera's target towards the eye; the normal of the plane through
// the object that faces the viewer.
glm::vec3 view_axis(const Camera& camera);
// Eq. 3's light on the observer's side (Fig. 2): l as it is when it lies in front of the plane
// facing the viewer (l.w >= 0), else its mirror image through that plane, l - 2 (l.w) w. A back
// light 30 degrees above the line of sight becomes a front light 30 degrees above it.
glm::vec3 observer_side(const glm::vec3& l, const glm::vec3& w);

// What a scene calls for: only these terms are compiled and evaluated.
Effects effects_for(const ward::Material& m, const Lighting& lighting, bool has_texture);

// The medium as the translucent mode sees it, in the mesh's own units: light from behind falls
// through thickness d as a diffusion slab transmits (transmitted_fraction: about exp(-sigma_tr d)
// deep inside, with the diffusion approximation's effective transport
// coefficient sqrt(3 sigma_a (sigma_a + sigma_s (1 - g))) per RGB channel, converted from 1/mm at
// the print size), and scatters forward by Henyey-Greenstein's g, a lobe that fades with the
// scattering events along the light's path (transmitted_g).
struct Translucency {
  glm::vec3 sigma_tr{0.0f};  // 1 / mesh unit
  float g = 0.0f;
  float sigma_s = 0.0f;      // scattering coefficient (mean of the channels), 1 / mesh unit; 0: the lobe never fades
  // Diffusion through a slab (transmittance): 2 z_b per channel in mesh units; 0: Beer-Lambert.
  glm::vec3 slab_b{0.0f};
  ward::Boundary boundary;   // the medium's dielectric boundary: its reflection and Fresnel
  // Under a lamp: the share of the diffuse light entering at the lit face that the back form sends
  // on through the object (the rest scatters back out where it entered); bench translucency's
  // rows "translucent, back share S" measure it against the reference.
  float back_share = 0.5f;
};
// back_share as the shading uses it: in [0, 1], 0.5 when not finite.
inline float back_share(const Translucency& t) {
  return std::isfinite(t.back_share) ? std::clamp(t.back_share, 0.0f, 1.0f) : 0.5f;
}

inline constexpr int kAlbedoTable = 17;
// The table of ShadingContext::boundary_albedo for a boundary.
std::array<float, kAlbedoTable> boundary_albedo_table(const ward::Boundary& b);
// Linear interpolation in it at cos_o (clamped to [0, 1]).
float boundary_albedo_at(const std::array<float, kAlbedoTable>& table, float cos_o);

struct ShadingContext {
  Effects effects;
  glm::vec3 light_dir{0, 1, 0};  // unit; directional variants
  const Environment* environment = nullptr;  // environment variants
  glm::vec3 front_light_dir{0, 1, 0};  // observer_side(light_dir, view axis)
  std::array<glm::vec3, 9> front_sh{};  // observer_side_irradiance_sh (environment variants)
  glm::vec3 lights{1.0f};               // Eq. 3's sum of L_i: 1, or the folded environment's
  Translucency medium;
  // Translucent mode: the back form's share, by the angle between light and view: max(0, -l.w)
  // for a lamp (0 in front of the plane facing the viewer, 1 straight behind), 1 under the
  // environment (its light from behind comes through the thickness).
  float back_weight = 0.0f;
  float shadow_epsilon = 0.0f;  // light_depth below this is lit (the depth map's bias), mesh units
  // Translucent mode under the environment: the boundary's reflection_albedo at n.v = k / 16,
  // k = 0..16 (dielectric.h), once per image; boundary_albedo_at interpolates it.
  std::array<float, kAlbedoTable> boundary_albedo{};
};

// The depth map's view from a directional light l onto a sphere (centre, radius) holding the
// mesh: orthographic, the sphere between near and far; `epsilon` is the depth below which a point
// counts as the first surface the light meets (two texels of the map, in mesh units).
struct LightView {
  glm::mat4 view_proj{1.0f};
  float near_plane = 0, far_plane = 1, epsilon = 0;
};
LightView light_view(const glm::vec3& l, const glm::vec3& centre, float radius, int map_size);
// Visibility from a light_depth: 1 below epsilon, 0 from 2 epsilon, smooth between.
float shadow_visibility(float light_depth, float epsilon);
// The context of one image: the light, and the light on the observer's side, for this camera.
ShadingContext make_shading_context(Effects effects, const Lighting& lighting, const Camera& camera,
                                    const Environment* environment, const Translucency& medium = {});

// Henyey-Greenstein's phase function relative to isotropic (4 pi p_HG): 1 for g = 0, above 1
// towards the forward direction (cos_theta = 1) for g > 0; g clamped to [-0.95, 0.95].
float phase_lobe(float g, float cos_theta);
// The mean cosine of light that has scattered n = max(1, sigma_s d) times along a path of length d:
// the n-fold convolution of Henyey-Greenstein g has mean cosine g^n, and is close to HG(g^n), so
// light through a thin part keeps the medium's forward lobe and light through many transport
// mean free paths leaves isotropically (the similarity relation's limit). g |g|^(n-1): the sign kept.
float transmitted_g(float g, float sigma_s, float d);
// What of the light that enters at a lit face reaches a point a path d behind it, relative to a
// point at the face itself: with slab_b = 2 z_b > 0 the diffusion approximation's slab with
// extrapolated boundaries, sinh(sigma_tr b) / sinh(sigma_tr (d + b)) (b / (d + b) without
// absorption), which falls as exp(-sigma_tr d) times (1 - exp(-2 sigma_tr b)) deep inside; with
// slab_b = 0, Beer-Lambert's exp(-sigma_tr d). Per channel, finite, in [0, 1].
glm::vec3 transmitted_fraction(const glm::vec3& sigma_tr, const glm::vec3& slab_b, float d);

// Linear radiance of one pixel, exactly as the GPU computes it (finite, 0..kMaxRadiance).
glm::vec3 shade(const ward::Sample& s, const ward::Material& m, const ShadingContext& ctx);

}  // namespace lucent
