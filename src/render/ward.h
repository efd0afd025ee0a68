// The translucency shading of Domon et al. (contrast-reversing-rendering, Eq. 3-7) on Ward's
// isotropic BRDF (Eq. 5), as the C++ twin of the GLSL in shading_glsl.cpp. Header-only so that
// the CPU renderer, the benchmarks and the tests all use this one formula.
//
// Radiance leaving a point lit by a light of incident radiance-scale L_i from direction l:
//   diffuse  = rho_d * albedo * L_i * cos(theta_i)                    (the GL "diffuse")
//   specular = rho_s * L_i * cos(theta_i) * pi * Ward_spec(l, v)        (Ward's lobe times E cos)
//            = rho_s * L_i * sqrt(cos(theta_i) / cos(theta_o)) * exp(-tan^2(delta) / alpha^2) / (4 alpha^2)
//   opaque   (Eq. 6): ambient + diffuse + specular
//   reversed (Eq. 3): ambient + albedo * max(0, L_i - a * L_i - I_front) + specular
//                     (Eq. 7: L_i = 1, a = 0, albedo = 1)
// with ambient = k_a * rho_d * albedo. I_front = rho_d * L_i * cos(theta_f) is the diffuse term
// with the light on the observer's side (Fig. 2a, Eq. 1): the light itself when it is in front of
// the plane facing the viewer, its mirror image through that plane when it is behind (shading.h,
// observer_side). The reversed term is light that has passed through the medium, so the medium's
// colour (base colour times texture) colours it as a whole: reversing each channel on its own
// would invert the hue. Under environment lighting, L_i * cos becomes the irradiance E(n) / pi
// from 9 spherical-harmonic coefficients (I_front: of the environment folded to the observer's
// side, and L_i the sum over its directions, Eq. 3 being linear in the lights: the integral of
// its radiance over the sphere, divided by pi), and the specular term becomes rho_s times the
// environment prefiltered by a lobe of width alpha (see environment.h).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "render/dielectric.h"

namespace lucent::ward {

// opaque: Eq. 6; reversed: Eq. 3/7 as the paper defines them; translucent: the paper's forms
// lifted past its limits (thickness, phase function, oblique light; see combine()).
enum class Mode { Opaque, Reversed, Translucent };

inline const char* mode_name(Mode m) {
  return m == Mode::Opaque ? "opaque" : m == Mode::Reversed ? "reversed" : "translucent";
}
// "opaque", "reversed" or "translucent"; false for anything else.
inline bool parse_mode(const std::string& s, Mode& out) {
  for (Mode m : {Mode::Opaque, Mode::Reversed, Mode::Translucent})
    if (s == mode_name(m)) {
      out = m;
      return true;
    }
  return false;
}
inline constexpr const char* kModeList = "opaque, reversed or translucent";

struct Material {
  float rho_d = 0.7f;       // diffuse reflectance
  float rho_s = 0.06f;      // specular reflectance
  float alpha = 0.12f;      // roughness (spread of the lobe), clamped to [kMinAlpha, 1]
  float absorption = 0.0f;  // a of Eq. 3
  float incident = 1.0f;    // L_i of Eq. 3
  float ambient = 0.05f;    // k_a
  glm::vec3 base_color{1.0f, 1.0f, 1.0f};
  Mode mode = Mode::Reversed;
};

// Guards that keep every pixel finite; the GLSL uses the same numbers.
inline constexpr float kMinAlpha = 1e-4f;
inline constexpr float kMinCos = 1e-4f;       // cos(theta) floor in Ward's 1/sqrt(cos cos)
inline constexpr float kMaxRadiance = 1e6f;   // no pixel exceeds this (RGBA32F targets, float EXR)

inline float clamp_alpha(float a) { return std::isfinite(a) ? std::clamp(a, kMinAlpha, 1.0f) : 1.0f; }

// Ward's specular lobe times pi * cos(theta_i) (the 4 pi alpha^2 of Eq. 5 with pi * cos folded
// in). n, l, v are unit vectors; returns 0 below the horizon of l or v.
inline float ward_specular(const glm::vec3& n, const glm::vec3& l, const glm::vec3& v, float alpha) {
  const float ci = glm::dot(n, l), co = glm::dot(n, v);
  if (!(ci > 0.0f) || !(co > 0.0f)) return 0.0f;
  const glm::vec3 hsum = l + v;
  const float hlen = glm::length(hsum);
  if (!(hlen > 1e-12f)) return 0.0f;  // l = -v: no half vector
  const float cd = std::clamp(glm::dot(n, hsum / hlen), 1e-6f, 1.0f);  // cos(delta)
  const float tan2 = (1.0f - cd * cd) / (cd * cd);
  const float a = clamp_alpha(alpha);
  const float lobe = std::exp(-tan2 / (a * a)) / (4.0f * a * a);
  const float ratio = std::sqrt(std::max(ci, kMinCos) / std::max(co, kMinCos));
  return std::min(lobe * ratio, kMaxRadiance);
}

// Per pixel inputs that both the GPU and the twin see.
struct Sample {
  glm::vec3 normal;        // shading normal, any length (0: no light but ambient)
  glm::vec3 to_eye;        // unit
  glm::vec3 albedo{1.0f};  // texture value (linear), 1 without texture
  float thickness = 0.0f;  // material behind the point, mesh units (translucent mode)
  // With shadows: how far the directional light travels through the object to reach the point
  // (mesh units; 0: the first surface it meets, lit), from the depth map.
  float light_depth = 0.0f;
  float occlusion = 1.0f;  // AO of Eq. 1 at the point (1: open), with occlusion
};

struct Terms {
  glm::vec3 ambient{0.0f}, diffuse{0.0f}, specular{0.0f};
  glm::vec3 front{0.0f};      // I_front of Eq. 3: rho_d L_i cos with the light on the observer's side, uncoloured
  glm::vec3 colour{1.0f};     // the medium's colour: base colour times texture
  glm::vec3 lights{1.0f};     // the sum of the lights' scales (one lamp: 1; an environment: its integral / pi)
  float visibility = 1.0f;    // of the directional light (shadows), 1 without them
  // Translucent: what the boundary lets through (1 - Fresnel, relative to normal incidence) on
  // the light's way in at this point (the direct diffuse) and on its way out towards the eye.
  float through_in = 1.0f, through_out = 1.0f;
  // Translucent mode: the light that enters the object on the way to the point (uncoloured),
  // and what of it comes through (attenuation along its path times the phase lobe).
  glm::vec3 behind{0.0f}, transmit{0.0f};
};

// The translucent mode's boundary: the medium's dielectric (index of refraction, GGX roughness;
// render/medium.h), whose reflection replaces Ward's lobe there (Eq. 5 stays the paper's modes').
struct Boundary {
  float ior = 1.5f;
  float roughness = 0.0f;  // GGX alpha; below dielectric::kSmoothAlpha treated as that
};

// Directional light (top, front, back, free): l unit, towards the light; l_front the same light
// on the observer's side (observer_side in shading.h).
// `back` (translucent mode): how far the light is behind the object, 0 in front of the plane
// facing the viewer to 1 straight behind it; the back form's terms are blended in by it.
inline Terms directional_terms(const Sample& s, const Material& m, const glm::vec3& l, const glm::vec3& l_front,
                               float back = 0.0f, const Boundary& boundary = {}) {
  Terms t;
  const glm::vec3 albedo = m.base_color * s.albedo;
  t.colour = albedo;
  t.ambient = m.ambient * m.rho_d * albedo;
  const float len = glm::length(s.normal);
  if (!(len > 1e-20f) || !std::isfinite(len)) return t;
  const glm::vec3 n = s.normal / len;
  const float ci = std::max(glm::dot(n, l), 0.0f);
  t.diffuse = m.rho_d * albedo * (m.incident * ci);
  t.front = glm::vec3(m.rho_d * m.incident * std::max(glm::dot(n, l_front), 0.0f));
  t.behind = glm::vec3(m.incident * std::max(-glm::dot(n, l), 0.0f));
  if (m.mode != Mode::Translucent) {
    t.specular = glm::vec3(m.rho_s * m.incident * ward_specular(n, l, s.to_eye, m.alpha));
    return t;
  }
  // The translucent mode: the boundary is the medium's rough dielectric, whose reflection of the
  // lamp (the microfacet model the path tracer samples; most of what a back lamp shows on a
  // translucent object is its grazing glint) replaces Ward's lobe; rho_s = 0 still turns it off.
  // With the back form, the light's way in and out through it loses what Fresnel reflects.
  const float eta = dielectric::shading_ior(boundary.ior);
  if (m.rho_s > 0.0f)
    t.specular = glm::vec3(m.incident * dielectric::lamp_reflection(n, l, s.to_eye, eta, boundary.roughness));
  if (back > 0.0f) {
    const float f0 = dielectric::fresnel(1.0f, 1.0f, eta);  // at most 0.36 (index 4)
    const float out = (1.0f - dielectric::fresnel(std::max(glm::dot(n, s.to_eye), 0.0f), 1.0f, eta)) / (1.0f - f0);
    const float in = (1.0f - dielectric::fresnel(ci, 1.0f, eta)) / (1.0f - f0);
    t.through_out = 1.0f + back * (out - 1.0f);
    t.through_in = 1.0f + back * (in - 1.0f);
  }
  return t;
}

// Eq. 6 or Eq. 3/7, then the guards: finite, non-negative, at most kMaxRadiance.
inline glm::vec3 combine(const Terms& t, const Material& m, bool use_ambient = true, bool use_diffuse = true,
                         bool use_specular = true) {
  glm::vec3 out = use_ambient ? t.ambient : glm::vec3(0.0f);
  if (use_diffuse) {
    const float li = m.incident, a = m.absorption;
    const glm::vec3 reversed = t.colour * glm::max((li - a * li) * t.lights - t.front, glm::vec3(0.0f));
    if (m.mode == Mode::Opaque) out += t.visibility * t.diffuse;
    else if (m.mode == Mode::Reversed) out += reversed;
    // The front form (Eq. 1: the light's own diffuse where it arrives) and the back form (Eq. 2's
    // transmitted light, L_i - t L_i, lifted to a path of length d: the diffusion slab's
    // transmittance, about exp(-sigma_tr d) deep inside (shading.h, transmitted_fraction), concentrated
    // by the phase lobe) for the light that enters elsewhere on its way to the point.
    else out += t.through_out * (t.through_in * t.visibility * t.diffuse + t.colour * t.transmit * (1.0f - a) * t.behind);
  }
  if (use_specular) out += t.visibility * t.specular;
  for (int c = 0; c < 3; ++c) {
    float& x = out[c];
    x = std::isfinite(x) ? std::clamp(x, 0.0f, kMaxRadiance) : 0.0f;
  }
  return out;
}

}  // namespace lucent::ward
