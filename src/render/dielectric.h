// The closed forms of a rough dielectric boundary, shared by the path tracer, which samples them
// (pathtrace/scattering.h), and the translucent mode of the shader, which evaluates them for a lamp
// (ward.h; the GLSL twin in shading_glsl.cpp): the unpolarised Fresnel reflectance, the GGX
// (Trowbridge-Reitz) distribution and Smith's masking for it (Walter et al. 2007; height-correlated
// G2, Heitz 2014). Functions of cosines; finite for every finite input, grazing angles included.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace lucent::dielectric {

// Unpolarised Fresnel reflectance for light meeting the interface at cos_a (>= 0) on the side of
// index eta_a, the other side having eta_b. 1 under total internal reflection.
inline float fresnel(float cos_a, float eta_a, float eta_b) {
  cos_a = std::clamp(cos_a, 0.0f, 1.0f);
  const float r = eta_a / eta_b;
  const float sin2_b = r * r * (1.0f - cos_a * cos_a);
  if (sin2_b >= 1.0f) return 1.0f;
  const float cos_b = std::sqrt(1.0f - sin2_b);
  const float rs = (eta_a * cos_a - eta_b * cos_b) / (eta_a * cos_a + eta_b * cos_b);
  const float rp = (eta_b * cos_a - eta_a * cos_b) / (eta_b * cos_a + eta_a * cos_b);
  const float f = 0.5f * (rs * rs + rp * rp);
  return std::isfinite(f) ? std::clamp(f, 0.0f, 1.0f) : 1.0f;
}

// GGX's density of microfacet normals at cos_m from the macro normal (0 below it).
inline float ggx_d(float cos_m, float alpha) {
  if (cos_m <= 0.0f) return 0.0f;
  const float a2 = alpha * alpha, c2 = cos_m * cos_m;
  const float k = c2 * (a2 - 1.0f) + 1.0f;
  return a2 / (3.14159265358979323846f * k * k);
}

// Smith's Lambda for GGX, for a direction at cos_w from the macro normal; grazing: fully masked.
inline float ggx_lambda(float cos_w, float alpha) {
  const float c2 = cos_w * cos_w;
  if (c2 <= 0.0f) return 1e12f;
  const float tan2 = std::max(0.0f, 1.0f - c2) / c2;
  return 0.5f * (-1.0f + std::sqrt(1.0f + alpha * alpha * tan2));
}

// The roughness below which the shader treats the boundary as this smooth: a lamp of the booths'
// size (about 1 degree) reflected in a polished surface spreads over about this GGX alpha, where a
// point light would give an invisible highlight.
inline constexpr float kSmoothAlpha = 0.02f;

// The index and roughness as the shading uses them: an index in [1, 4] (the media's own bounds),
// 1.5 when not finite; a roughness in [kSmoothAlpha, 1], 1 when not finite.
inline float shading_ior(float ior) { return std::isfinite(ior) ? std::clamp(ior, 1.0f, 4.0f) : 1.5f; }
inline float shading_alpha(float alpha) { return std::isfinite(alpha) ? std::clamp(alpha, kSmoothAlpha, 1.0f) : 1.0f; }

// What a directional lamp of radiance scale L_i = 1 (irradiance pi at normal incidence) reflects
// off the rough boundary of index `ior` towards v: the microfacet BRDF times pi n.l,
// pi F(v.h) D(n.h) G2(v, l) / (4 n.v). n, l, v unit; 0 below the horizon of l or v; alpha is the
// GGX roughness, at least kSmoothAlpha. The path tracer's boundary, as its test writes it out.
inline float lamp_reflection(const glm::vec3& n, const glm::vec3& l, const glm::vec3& v, float ior, float alpha_in) {
  const float ci = glm::dot(n, l), co = glm::dot(n, v);
  if (!(ci > 0.0f) || !(co > 0.0f)) return 0.0f;
  const glm::vec3 hs = l + v;
  const float hl = glm::length(hs);
  if (!(hl > 1e-12f)) return 0.0f;
  const glm::vec3 h = hs / hl;
  const float alpha = shading_alpha(alpha_in), eta = shading_ior(ior);
  const float f = fresnel(glm::dot(v, h), 1.0f, eta);
  const float g2 = 1.0f / (1.0f + ggx_lambda(co, alpha) + ggx_lambda(ci, alpha));
  const float r = 3.14159265358979323846f * f * ggx_d(glm::dot(n, h), alpha) * g2 / (4.0f * std::max(co, 1e-4f));
  return std::isfinite(r) ? std::clamp(r, 0.0f, 1e6f) : 0.0f;
}

// What the boundary reflects towards a view at cos_o of light arriving evenly from the whole
// hemisphere, (1 / pi) times the integral of lamp_reflection over the lamp's directions: its
// directional albedo, about F0 when seen face-on and, at grazing views, well below Fresnel's 1
// (masking and the lobe leaving the horizon take their share). The environment's reflection is
// the prefiltered environment times this. Midpoint quadrature over the GGX distribution of
// microfacet normals, cells x cells of them.
inline float reflection_albedo(float cos_o_in, float ior, float alpha_in, int cells = 32) {
  const float co = std::isfinite(cos_o_in) ? std::clamp(cos_o_in, 1e-3f, 1.0f) : 1.0f;
  const float alpha = shading_alpha(alpha_in), eta = shading_ior(ior);
  const glm::vec3 v(std::sqrt(1.0f - co * co), 0.0f, co);
  const int n = std::clamp(cells, 1, 1024);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    // cos^2 of the microfacet normal's angle, drawn from D cos: (1 - u) / (1 + (alpha^2 - 1) u).
    const float u = (float(i) + 0.5f) / float(n);
    const float c2 = (1.0f - u) / (1.0f + (alpha * alpha - 1.0f) * u);
    const float ch = std::sqrt(std::clamp(c2, 0.0f, 1.0f)), sh = std::sqrt(std::max(0.0f, 1.0f - c2));
    for (int j = 0; j < n; ++j) {
      const float phi = 6.28318530717958647692f * (float(j) + 0.5f) / float(n);
      const glm::vec3 h(sh * std::cos(phi), sh * std::sin(phi), ch);
      const float vh = glm::dot(v, h);
      if (!(vh > 0.0f)) continue;
      const glm::vec3 l = 2.0f * vh * h - v;
      if (!(l.z > 0.0f)) continue;
      const float g2 = 1.0f / (1.0f + ggx_lambda(co, alpha) + ggx_lambda(l.z, alpha));
      sum += double(fresnel(vh, 1.0f, eta) * g2 * vh / (co * ch));
    }
  }
  const float a = float(sum / double(n * n));
  return std::isfinite(a) ? std::clamp(a, 0.0f, 1.0f) : 0.0f;
}

}  // namespace lucent::dielectric
