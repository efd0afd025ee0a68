// What fills a translucent object for the path-traced reference: a homogeneous medium (scattering
// and absorption per RGB channel, Henyey-Greenstein anisotropy) inside a dielectric boundary
// (index of refraction, GGX roughness). Coefficients are per millimetre at the object's print
// size, so a stimulus means what the printed object would. Plain data: the shader ignores it,
// pathtrace/ reads it.
#pragma once

#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "core/result.h"

namespace lucent {

struct Medium {
  glm::vec3 sigma_s{1.0f};  // scattering coefficient, 1/mm
  glm::vec3 sigma_a{0.01f}; // absorption coefficient, 1/mm
  float g = 0.0f;           // Henyey-Greenstein mean cosine, -1 < g < 1
  float ior = 1.5f;         // index of refraction of the object (the outside is 1); 1: index-matched
  float roughness = 0.0f;   // GGX alpha of the boundary; 0: smooth
  float size_mm = 100.0f;   // the object's largest bounding-box extent at print size
  std::string preset;       // the preset it came from, if any

  glm::vec3 sigma_t() const { return sigma_s + sigma_a; }
  // The diffusion approximation's effective transport coefficient, 1/mm: how fast diffuse light
  // falls with depth, sqrt(3 sigma_a (sigma_a + sigma_s (1 - g))) per channel.
  glm::vec3 sigma_tr() const;
  // The diffusion approximation's extrapolation distance at both faces of a slab, 2 z_b = 4 A D in
  // mm per channel (D = 1 / (3 sigma_t'), A from the boundary's diffuse Fresnel reflectance at this
  // ior): where the diffuse fluence would fall to zero outside the surface.
  glm::vec3 slab_extrapolation() const;
  bool empty() const;         // sigma_s = sigma_a = 0: no volume to trace
};

struct MediumPreset {
  const char* name;
  glm::vec3 sigma_s_reduced, sigma_a;  // 1/mm (published as reduced scattering sigma_s' = sigma_s (1 - g))
  float ior;
  const char* source;
};

// The shipped presets (Jensen et al. 2001, Table 2: measured reduced scattering and absorption
// coefficients of marble, milks, skins, cream, ketchup, apple; jade from the mental ray
// documentation's table, which extends Jensen's), isotropic (g = 0, so sigma_s is the published
// sigma_s'). Each carries its source.
const std::vector<MediumPreset>& medium_presets();
// The boundary roughness a preset gets: the tables give none, and a printed part's surface is
// matte; a rough boundary also lets next-event estimation reach a booth lamp through it.
inline constexpr float kPresetRoughness = 0.2f;
Result<Medium> medium_preset(const std::string& name);

// Refuses what the path tracer cannot render: a negative or non-finite coefficient, |g| >= 1,
// ior below 1 or above 4, roughness outside [0, 1], a size that is not positive. `where` names
// the file and key ("jade.toml:12: medium").
Status validate_medium(const Medium& m, const std::string& where);

}  // namespace lucent
