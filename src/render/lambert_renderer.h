// A plain Lambert renderer: the foundation's offscreen and window drawing path. The
// translucency shader (Ward with reversed diffuse) replaces its shading later; the plumbing
// (GPU mesh, framebuffer, camera) stays.
#pragma once

#include <glm/vec3.hpp>

#include "core/colour.h"  // srgb_encode, the display transform
#include "core/image.h"
#include "core/mesh.h"
#include "core/result.h"
#include "render/camera.h"

namespace lucent {

struct LambertParams {
  glm::vec3 albedo{0.7f, 0.7f, 0.7f};
  glm::vec3 light_dir{0.4f, 0.8f, 0.6f};  // towards the light, world space (normalised on use)
  float light_intensity = 0.9f;
  float ambient = 0.1f;                   // added irradiance, in units of the light's
  glm::vec3 background{0.1f, 0.1f, 0.12f};  // display (sRGB-encoded) values
};

// The shading both the GPU and tests use: linear radiance before display encoding.
// n need not be normalised; a zero n gives the ambient term only.
glm::vec3 lambert_shade(const glm::vec3& n, const LambertParams& p);

// The display transform of every Lucent render: linear [0, 1] to sRGB-encoded [0, 1], clamped.


struct RenderSize {
  int width = 800, height = 600;
};

// Renders `mesh` with a current GL context; the caller owns the context.
Result<Image> render_lambert(const Mesh& mesh, const Camera& camera, const LambertParams& params, RenderSize size);

}  // namespace lucent
