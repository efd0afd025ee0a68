// Cameras that frame an object, shared by the GL renderer and the CPU renderers.
#pragma once

#include <optional>

#include <glm/vec2.hpp>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "core/mesh.h"

namespace lucent {

struct Camera {
  glm::vec3 eye{0, 0, 3}, target{0, 0, 0}, up{0, 1, 0};
  float vertical_fov_deg = 30.0f;  // ignored when orthographic
  bool orthographic = false;
  float ortho_half_height = 1.0f;
  float near_plane = 0.01f, far_plane = 100.0f;

  glm::mat4 view() const;
  glm::mat4 projection(float aspect) const;
  // Where a world point lands on a width x height image, in pixels from the top-left corner
  // (x right, y down); empty when it is behind the camera. What the app marks places with.
  std::optional<glm::vec2> to_pixels(const glm::vec3& world, int width, int height) const;
};

// A perspective camera that looks at the bounds' centre from `direction` (pointing from the
// object to the eye) and fits the bounding sphere in the frame with `margin` (1.1 = 10 % room).
Camera frame_bounds(const Bounds& bounds, float aspect, glm::vec3 direction = {0.35f, 0.25f, 1.0f},
                    float margin = 1.1f, float vertical_fov_deg = 30.0f);
// The same for a sphere: its outline spans 1 / margin of the narrower side of the frame.
Camera frame_sphere(const glm::vec3& centre, float radius, float aspect, glm::vec3 direction = {0.35f, 0.25f, 1.0f},
                    float margin = 1.1f, float vertical_fov_deg = 30.0f);
// The smallest sphere about the bounds' centre that holds every vertex (at most half the
// bounds' diagonal, and often much less: a round object fills its box's corners with nothing).
float bounding_radius(const Mesh& mesh, const glm::vec3& centre);

}  // namespace lucent
