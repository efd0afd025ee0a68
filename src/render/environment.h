// Environment lighting for the "diffused" booth: an equirectangular HDR map reduced to what the
// shader reads: 9 spherical-harmonic coefficients of irradiance (Ramamoorthi & Hanrahan 2001) and
// a stack of maps prefiltered by Ward-like lobes of increasing roughness. The GPU and the C++
// twin read the same numbers.
#pragma once

#include <array>
#include <filesystem>
#include <vector>

#include <glm/vec3.hpp>

#include "core/image.h"
#include "core/result.h"

namespace lucent {

struct Environment {
  std::array<glm::vec3, 9> irradiance_sh{};  // E(n) = sum_k c_k Y_k(n), cosine lobe folded in
  int width = 0, height = 0;                 // of each prefiltered level
  std::vector<float> level_alpha;            // roughness of each level, increasing
  std::vector<std::vector<glm::vec3>> levels;  // RGB radiance, rows top (+y) to bottom
  int radiance_width = 0, radiance_height = 0;  // of radiance, a small copy of the (scaled) map
  std::vector<glm::vec3> radiance;           // for irradiance of changed maps (observer_side_irradiance_sh)
  float scale = 1.0f;                        // applied to the source so its mean luminance is 1
  std::string source;                        // file name, or "procedural"
};

// Equirectangular convention shared with the GLSL: +y up, u = 0.5 + atan2(x, -z) / 2pi,
// v = acos(y) / pi (v = 0 at the zenith).
glm::vec3 equirect_direction(float u, float v);
void equirect_uv(const glm::vec3& d, float& u, float& v);

// Builds the environment from a float RGB(A) equirectangular image (2:1).
Result<Environment> make_environment(const Image& equirect, const std::string& source);
// Reads .hdr or .exr through OpenImageIO, then make_environment.
Result<Environment> load_environment(const std::filesystem::path& path);
// The built-in default: a bright overcast sky, a warm floor and one window-like patch, so that
// shading and highlights have direction.
Environment make_procedural_environment();
// The equirectangular image (256 x 128, linear RGB) that make_procedural_environment reduces.
Image procedural_environment_image();

// E(n) from the SH coefficients (n unit). Never negative.
glm::vec3 environment_irradiance(const Environment& env, const glm::vec3& n);
glm::vec3 sh_irradiance(const std::array<glm::vec3, 9>& sh, const glm::vec3& n);

// The environment folded to the observer's side, for Eq. 3's I_front: every direction behind the
// plane through the object that faces the viewer (normal w, unit, towards the eye) mirrored to
// its front, L'(d) = L(d) + L(M d) in front and 0 behind, M d = d - 2 (d.w) w.
struct FoldedEnvironment {
  std::array<glm::vec3, 9> irradiance_sh{};  // of L'
  glm::vec3 lights{0.0f};  // Eq. 3's sum of L_i: the integral of L' over the sphere / pi (4 for a uniform sky of 1)
};
FoldedEnvironment fold_to_observer_side(const Environment& env, const glm::vec3& w);
// The prefiltered radiance towards direction d for roughness alpha: bilinear in each level, linear
// between the two levels around alpha in log(alpha).
glm::vec3 environment_prefiltered(const Environment& env, const glm::vec3& d, float alpha);

}  // namespace lucent
