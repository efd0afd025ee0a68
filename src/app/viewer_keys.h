// The viewer's keys for the shader and the camera, shared by `lucent view` and the app's Stimulus
// workspace: the paper changes reversed diffuse reflectance, specular reflectance and roughness by
// keyboard (Q/A, W/S, E/D), M switches the mode, the arrows orbit.
#pragma once

#include <GLFW/glfw3.h>

#include <algorithm>

#include "render/ward.h"

namespace lucent::cli {

// Applies one key to the material or the camera's azimuth and elevation (degrees); false when
// the key is not one of these.
inline bool apply_viewer_key(int key, ward::Material& m, float& azimuth, float& elevation) {
  switch (key) {
    case GLFW_KEY_Q: m.rho_d = std::min(1.0f, m.rho_d + 0.05f); return true;
    case GLFW_KEY_A: m.rho_d = std::max(0.0f, m.rho_d - 0.05f); return true;
    case GLFW_KEY_W: m.rho_s = std::min(1.0f, m.rho_s + 0.02f); return true;
    case GLFW_KEY_S: m.rho_s = std::max(0.0f, m.rho_s - 0.02f); return true;
    case GLFW_KEY_E: m.alpha = std::min(1.0f, m.alpha * 1.25f); return true;
    case GLFW_KEY_D: m.alpha = std::max(ward::kMinAlpha, m.alpha / 1.25f); return true;
    case GLFW_KEY_M:  // opaque -> reversed -> translucent -> opaque
      m.mode = m.mode == ward::Mode::Opaque ? ward::Mode::Reversed
               : m.mode == ward::Mode::Reversed ? ward::Mode::Translucent
                                                : ward::Mode::Opaque;
      return true;
    case GLFW_KEY_LEFT: azimuth -= 5.0f; return true;
    case GLFW_KEY_RIGHT: azimuth += 5.0f; return true;
    case GLFW_KEY_UP: elevation = std::min(85.0f, elevation + 5.0f); return true;
    case GLFW_KEY_DOWN: elevation = std::max(-85.0f, elevation - 5.0f); return true;
    default: return false;
  }
}

// A mouse drag of (dx, dy) pixels orbits the camera: 0.4 degrees a pixel, elevation within +-85.
inline void orbit_drag(float dx, float dy, float& azimuth, float& elevation) {
  azimuth += dx * 0.4f;
  elevation = std::clamp(elevation + dy * 0.4f, -85.0f, 85.0f);
}

}  // namespace lucent::cli
