// Direction sampling the ray-casting stages share (no Embree types): an orthonormal basis around a
// normal and the cosine-weighted hemisphere.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/vec3.hpp>

namespace lucent::raytrace {

// An orthonormal basis (t, b, n) around a unit normal (Duff et al. 2017).
inline void basis(const glm::vec3& n, glm::vec3& t, glm::vec3& b) {
  const float sign = std::copysign(1.0f, n.z);
  const float a = -1.0f / (sign + n.z), c = n.x * n.y * a;
  t = glm::vec3(1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x);
  b = glm::vec3(c, sign + n.y * n.y * a, -n.y);
}

// A cosine-weighted direction around n (with its basis t, b) from two uniform numbers in [0, 1).
inline glm::vec3 cosine_direction(double u1, double u2, const glm::vec3& t, const glm::vec3& b, const glm::vec3& n) {
  const float r = float(std::sqrt(u1)), phi = float(6.283185307179586 * u2);
  return r * std::cos(phi) * t + r * std::sin(phi) * b + float(std::sqrt(std::max(0.0, 1.0 - u1))) * n;
}

}  // namespace lucent::raytrace
