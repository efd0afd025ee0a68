// The local scattering models of the path tracer, header-only so that tests check each against
// its closed form: the Fresnel reflectance of a dielectric, refraction, the Henyey-Greenstein
// phase function, and the GGX (Trowbridge-Reitz) microfacet distribution with Smith's
// height-correlated masking (Walter et al. 2007; visible-normal sampling after Heitz 2018).
// Every function returns finite values for every finite input, including grazing angles,
// g -> +-1 and roughness -> 0.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "raytrace/sampling.h"
#include "render/dielectric.h"

namespace lucent::pathtrace {

inline constexpr float kPi = 3.14159265358979323846f;

using raytrace::basis;

// Unpolarised Fresnel reflectance (render/dielectric.h, which the translucent shader shares).
inline float fresnel_dielectric(float cos_a, float eta_a, float eta_b) { return dielectric::fresnel(cos_a, eta_a, eta_b); }

// The direction refracted from w (pointing away from the surface, on the side of m) through the
// interface with normal m (unit, on w's side), eta = eta_a / eta_b. False under total internal
// reflection.
inline bool refract(const glm::vec3& w, const glm::vec3& m, float eta, glm::vec3& out) {
  const float c = glm::dot(w, m);
  const float sin2_t = eta * eta * std::max(0.0f, 1.0f - c * c);
  if (sin2_t >= 1.0f) return false;
  const float cos_t = std::sqrt(1.0f - sin2_t);
  out = glm::normalize(-eta * w + (eta * c - cos_t) * m);
  return true;
}

inline glm::vec3 reflect(const glm::vec3& w, const glm::vec3& m) { return 2.0f * glm::dot(w, m) * m - w; }

// Henyey-Greenstein: the density of turning by angle theta (cos_theta between the old and the
// new direction of travel), per steradian. Integrates to 1 over the sphere.
inline float hg_phase(float cos_theta, float g) {
  const float d = 1.0f + g * g - 2.0f * g * std::clamp(cos_theta, -1.0f, 1.0f);
  return (1.0f - g * g) / (4.0f * kPi * d * std::sqrt(std::max(d, 1e-12f)));
}

// A new direction of travel drawn from Henyey-Greenstein around `forward` (unit); its pdf is
// hg_phase of the angle, so the sample's weight is 1.
inline glm::vec3 hg_sample(const glm::vec3& forward, float g, float u1, float u2) {
  float cos_t;
  if (std::abs(g) < 1e-3f) {
    cos_t = 1.0f - 2.0f * u1;
  } else {
    const float s = (1.0f - g * g) / (1.0f - g + 2.0f * g * u1);
    cos_t = (1.0f + g * g - s * s) / (2.0f * g);
  }
  cos_t = std::clamp(cos_t, -1.0f, 1.0f);
  const float sin_t = std::sqrt(std::max(0.0f, 1.0f - cos_t * cos_t)), phi = 2.0f * kPi * u2;
  glm::vec3 t, b;
  basis(forward, t, b);
  return glm::normalize(sin_t * std::cos(phi) * t + sin_t * std::sin(phi) * b + cos_t * forward);
}

// --- GGX, in a local frame where the macro normal is +z ------------------------------------------

inline float ggx_d(const glm::vec3& m, float alpha) { return dielectric::ggx_d(m.z, alpha); }
inline float ggx_lambda(const glm::vec3& w, float alpha) { return dielectric::ggx_lambda(w.z, alpha); }

inline float ggx_g1(const glm::vec3& w, float alpha) { return 1.0f / (1.0f + ggx_lambda(w, alpha)); }
inline float ggx_g2(const glm::vec3& wo, const glm::vec3& wi, float alpha) {
  return 1.0f / (1.0f + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha));
}

// The distribution of normals visible from wo (wo.z > 0): G1(wo) max(0, wo.m) D(m) / wo.z.
inline float ggx_vndf_pdf(const glm::vec3& wo, const glm::vec3& m, float alpha) {
  const float c = glm::dot(wo, m);
  if (!(c > 0.0f) || !(wo.z > 0.0f)) return 0.0f;
  return ggx_g1(wo, alpha) * c * ggx_d(m, alpha) / wo.z;
}

// A microfacet normal drawn from the visible normals (Heitz 2018, "Sampling the GGX Distribution
// of Visible Normals").
inline glm::vec3 ggx_sample_vndf(const glm::vec3& wo, float alpha, float u1, float u2) {
  const glm::vec3 vh = glm::normalize(glm::vec3(alpha * wo.x, alpha * wo.y, std::max(wo.z, 1e-7f)));
  const float len2 = vh.x * vh.x + vh.y * vh.y;
  const glm::vec3 t1 = len2 > 1e-14f ? glm::vec3(-vh.y, vh.x, 0.0f) / std::sqrt(len2) : glm::vec3(1, 0, 0);
  const glm::vec3 t2 = glm::cross(vh, t1);
  const float r = std::sqrt(u1), phi = 2.0f * kPi * u2;
  const float p1 = r * std::cos(phi);
  float p2 = r * std::sin(phi);
  const float s = 0.5f * (1.0f + vh.z);
  p2 = (1.0f - s) * std::sqrt(std::max(0.0f, 1.0f - p1 * p1)) + s * p2;
  const glm::vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0f, 1.0f - p1 * p1 - p2 * p2)) * vh;
  return glm::normalize(glm::vec3(alpha * nh.x, alpha * nh.y, std::max(1e-7f, nh.z)));
}

// The rough dielectric's BSDF times |wi.z| and the pdf of drawing wi by sample_rough (local frame,
// wo.z > 0, wo on the side of index eta_a). Radiance form: transmission carries (eta_a / eta_b)^2.
struct BsdfValue {
  float f_cos = 0.0f;  // f(wo, wi) |wi.z|
  float pdf = 0.0f;    // per steradian, including the choice between reflection and transmission
};

inline BsdfValue rough_dielectric_eval(const glm::vec3& wo, const glm::vec3& wi, float alpha, float eta_a,
                                       float eta_b) {
  BsdfValue v;
  if (!(wo.z > 0.0f) || wi.z == 0.0f) return v;
  if (wi.z > 0.0f) {  // reflection
    glm::vec3 m = wo + wi;
    const float ml = glm::length(m);
    if (!(ml > 1e-12f)) return v;
    m /= ml;
    const float om = glm::dot(wo, m);
    if (!(om > 0.0f)) return v;
    const float F = fresnel_dielectric(om, eta_a, eta_b);
    const float D = ggx_d(m, alpha), G = ggx_g2(wo, wi, alpha);
    v.f_cos = F * D * G / (4.0f * wo.z);
    v.pdf = F * ggx_vndf_pdf(wo, m, alpha) / (4.0f * om);
  } else {  // transmission
    if (eta_a == eta_b) return v;
    glm::vec3 m = -(eta_a * wo + eta_b * wi);
    const float ml = glm::length(m);
    if (!(ml > 1e-12f)) return v;
    m /= ml;
    if (m.z < 0.0f) m = -m;
    const float om = glm::dot(wo, m), im = glm::dot(wi, m);
    if (!(om > 0.0f) || !(im < 0.0f)) return v;
    const float F = fresnel_dielectric(om, eta_a, eta_b);
    if (F >= 1.0f) return v;
    const float D = ggx_d(m, alpha), G = ggx_g2(wo, wi, alpha);
    const float s = eta_a * om + eta_b * im;
    const float s2 = std::max(s * s, 1e-20f);
    // Walter et al. 2007, Eq. 21 with the view side's eta_a^2 (radiance), times |wi.z|.
    v.f_cos = std::abs(im) * om / wo.z * eta_a * eta_a * (1.0f - F) * D * G / s2;
    v.pdf = (1.0f - F) * ggx_vndf_pdf(wo, m, alpha) * eta_b * eta_b * std::abs(im) / s2;
  }
  if (!std::isfinite(v.f_cos) || !std::isfinite(v.pdf)) v = {};
  return v;
}

// Draws wi for wo (local frame, wo.z > 0) from the visible normals, then reflection with
// probability F or transmission. weight = f |wi.z| / pdf (G2 / G1(wo), times (eta_a / eta_b)^2
// when transmitted). False when the sampled direction falls on the wrong side (the energy that a
// single-scattering microfacet model loses).
struct BsdfSample {
  glm::vec3 wi{0.0f};
  float weight = 0.0f, pdf = 0.0f;
  bool transmitted = false;
};

inline bool rough_dielectric_sample(const glm::vec3& wo, float alpha, float eta_a, float eta_b, float u_choice,
                                    float u1, float u2, BsdfSample& s) {
  if (!(wo.z > 0.0f)) return false;
  const glm::vec3 m = ggx_sample_vndf(wo, alpha, u1, u2);
  const float om = glm::dot(wo, m);
  if (!(om > 0.0f)) return false;
  const float F = fresnel_dielectric(om, eta_a, eta_b);
  if (u_choice < F) {
    s.wi = reflect(wo, m);
    s.transmitted = false;
    if (!(s.wi.z > 0.0f)) return false;
  } else {
    if (!refract(wo, m, eta_a / eta_b, s.wi)) return false;
    s.transmitted = true;
    if (!(s.wi.z < 0.0f)) return false;
  }
  const BsdfValue v = rough_dielectric_eval(wo, s.wi, alpha, eta_a, eta_b);
  if (!(v.pdf > 0.0f)) return false;
  s.pdf = v.pdf;
  s.weight = v.f_cos / v.pdf;
  return std::isfinite(s.weight);
}

}  // namespace lucent::pathtrace
