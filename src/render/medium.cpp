#include "render/medium.h"

#include <algorithm>
#include <cmath>

namespace lucent {

bool Medium::empty() const {
  for (int c = 0; c < 3; ++c)
    if (sigma_s[c] > 0.0f || sigma_a[c] > 0.0f) return false;
  return true;
}

const std::vector<MediumPreset>& medium_presets() {
  static const char* kJensen =
      "Jensen, Marschner, Levoy, Hanrahan 2001, A Practical Model for Subsurface Light Transport, Table 2";
  static const std::vector<MediumPreset> presets = {
      {"marble", {2.19f, 2.62f, 3.00f}, {0.0021f, 0.0041f, 0.0071f}, 1.5f, kJensen},
      {"skimmilk", {0.70f, 1.22f, 1.90f}, {0.0014f, 0.0025f, 0.0142f}, 1.3f, kJensen},
      {"wholemilk", {2.55f, 3.21f, 3.77f}, {0.0011f, 0.0024f, 0.014f}, 1.3f, kJensen},
      {"skin1", {0.74f, 0.88f, 1.01f}, {0.032f, 0.17f, 0.48f}, 1.3f, kJensen},
      {"skin2", {1.09f, 1.59f, 1.79f}, {0.013f, 0.070f, 0.145f}, 1.3f, kJensen},
      {"cream", {7.38f, 5.47f, 3.15f}, {0.0002f, 0.0028f, 0.0163f}, 1.3f, kJensen},
      {"ketchup", {0.18f, 0.07f, 0.03f}, {0.061f, 0.97f, 1.45f}, 1.3f, kJensen},
      {"apple", {2.29f, 2.39f, 1.97f}, {0.0030f, 0.0034f, 0.046f}, 1.3f, kJensen},
      {"jade", {0.657f, 0.786f, 0.9f}, {0.00053f, 0.00123f, 0.00213f}, 1.3f,
       "NVIDIA mental ray misss_physical shader documentation (Autodesk Softimage 2012 / Maya 2011 help), "
       "'suggested coefficients based on empirical data'"},
  };
  return presets;
}

Result<Medium> medium_preset(const std::string& name) {
  std::string known;
  for (const MediumPreset& p : medium_presets()) {
    if (name == p.name) {
      Medium m;
      m.sigma_s = p.sigma_s_reduced;
      m.sigma_a = p.sigma_a;
      m.g = 0.0f;
      m.ior = p.ior;
      m.roughness = kPresetRoughness;
      m.preset = p.name;
      return m;
    }
    known += (known.empty() ? "" : ", ") + std::string(p.name);
  }
  return Error::bad_input("unknown medium preset '" + name + "' (known: " + known + ")");
}

Status validate_medium(const Medium& m, const std::string& where) {
  const char* names[3] = {"red", "green", "blue"};
  for (int c = 0; c < 3; ++c) {
    if (!std::isfinite(m.sigma_s[c]) || m.sigma_s[c] < 0.0f)
      return Error::bad_input(where + ": sigma_s (" + names[c] + ") must be finite and not negative");
    if (!std::isfinite(m.sigma_a[c]) || m.sigma_a[c] < 0.0f)
      return Error::bad_input(where + ": sigma_a (" + names[c] + ") must be finite and not negative");
  }
  if (!std::isfinite(m.g) || !(std::abs(m.g) < 1.0f))
    return Error::bad_input(where + ": g must lie strictly between -1 and 1 (Henyey-Greenstein)");
  if (!std::isfinite(m.ior) || m.ior < 1.0f || m.ior > 4.0f)
    return Error::bad_input(where + ": ior must be 1 to 4 (the object is denser than the air around it)");
  if (!std::isfinite(m.roughness) || m.roughness < 0.0f || m.roughness > 1.0f)
    return Error::bad_input(where + ": roughness must be 0 (smooth) to 1");
  if (!std::isfinite(m.size_mm) || !(m.size_mm > 0.0f))
    return Error::bad_input(where + ": size_mm must be a positive length");
  return {};
}

glm::vec3 Medium::sigma_tr() const {
  glm::vec3 out;
  for (int c = 0; c < 3; ++c) out[c] = std::sqrt(std::max(0.0f, 3.0f * sigma_a[c] * (sigma_a[c] + sigma_s[c] * (1.0f - g))));
  return out;
}

glm::vec3 Medium::slab_extrapolation() const {
  const float eta = std::max(ior, 1.0f);
  // Egan and Hilgeman's fit of the diffuse Fresnel reflectance (as in Jensen et al. 2001).
  const float fdr = -1.440f / (eta * eta) + 0.710f / eta + 0.668f + 0.0636f * eta;
  const float A = (1.0f + fdr) / std::max(1e-6f, 1.0f - fdr);
  glm::vec3 out;
  for (int c = 0; c < 3; ++c) {
    const float st = sigma_a[c] + sigma_s[c] * (1.0f - g);
    out[c] = st > 0.0f && std::isfinite(st) ? 4.0f * A / (3.0f * st) : 0.0f;
  }
  return out;
}

}  // namespace lucent
