#include "render/camera.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace lucent {

glm::mat4 Camera::view() const { return glm::lookAt(eye, target, up); }

glm::mat4 Camera::projection(float aspect) const {
  if (orthographic) {
    const float h = ortho_half_height, w = h * aspect;
    return glm::ortho(-w, w, -h, h, near_plane, far_plane);
  }
  return glm::perspective(glm::radians(vertical_fov_deg), aspect, near_plane, far_plane);
}

std::optional<glm::vec2> Camera::to_pixels(const glm::vec3& world, int width, int height) const {
  if (width <= 0 || height <= 0) return std::nullopt;
  const glm::vec4 c = projection(float(width) / float(height)) * view() * glm::vec4(world, 1.0f);
  if (!(c.w > 0.0f)) return std::nullopt;
  return glm::vec2((c.x / c.w * 0.5f + 0.5f) * float(width), (0.5f - c.y / c.w * 0.5f) * float(height));
}

Camera frame_bounds(const Bounds& bounds, float aspect, glm::vec3 direction, float margin, float vertical_fov_deg) {
  return frame_sphere(bounds.centre(), 0.5f * bounds.diagonal(), aspect, direction, margin, vertical_fov_deg);
}

float bounding_radius(const Mesh& mesh, const glm::vec3& centre) {
  float r2 = 0.0f;
  for (const glm::vec3& p : mesh.positions) {
    const glm::vec3 d = p - centre;
    r2 = std::max(r2, glm::dot(d, d));
  }
  return std::sqrt(r2);
}

Camera frame_sphere(const glm::vec3& centre, float radius_in, float aspect, glm::vec3 direction, float margin,
                    float vertical_fov_deg) {
  Camera cam;
  const float radius = std::isfinite(radius_in) ? std::max(radius_in, 1e-6f) : 1.0f;
  const float half_v = glm::radians(vertical_fov_deg) * 0.5f;
  // The narrower of the two fields of view decides the distance; the sphere's outline (a cone of
  // half-angle asin(r / d)) then spans 1 / margin of it.
  const float half_min = aspect >= 1.0f ? half_v : std::atan(std::tan(half_v) * aspect);
  const float dist = margin * radius / std::sin(half_min);
  const float len = glm::length(direction);
  const glm::vec3 dir = len > 0.0f ? direction / len : glm::vec3(0, 0, 1);
  cam.target = centre;
  cam.eye = cam.target + dir * dist;
  cam.up = std::abs(dir.y) > 0.99f ? glm::vec3(0, 0, -1) : glm::vec3(0, 1, 0);
  cam.vertical_fov_deg = vertical_fov_deg;
  cam.near_plane = std::max(dist - radius * 1.5f, dist * 1e-3f);
  cam.far_plane = dist + radius * 1.5f;
  return cam;
}

}  // namespace lucent
