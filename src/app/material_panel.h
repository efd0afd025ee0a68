// The shader's controls as ImGui widgets, shared by `lucent view` and the app's Stimulus
// workspace (the keys are in viewer_keys.h).
#pragma once

#include <imgui.h>

#include <vector>

#include "render/shading.h"
#include "render/ward.h"

namespace lucent::cli {

// Opaque (Eq. 6), reversed (Eq. 7) or translucent, and the lighting preset (an index into
// lighting_presets()).
inline void mode_and_lighting_controls(ward::Material& m, int& lighting, float combo_width = 0.0f) {
  int mode = int(m.mode);
  ImGui::RadioButton("opaque (Eq. 6)", &mode, int(ward::Mode::Opaque));
  ImGui::SameLine();
  ImGui::RadioButton("reversed (Eq. 7)", &mode, int(ward::Mode::Reversed));
  ImGui::SameLine();
  ImGui::RadioButton("translucent", &mode, int(ward::Mode::Translucent));
  m.mode = ward::Mode(mode);
  std::vector<const char*> names;
  for (const LightingPresetInfo& info : lighting_presets()) names.push_back(info.name);
  if (combo_width > 0.0f) ImGui::SetNextItemWidth(combo_width);
  ImGui::Combo("lighting", &lighting, names.data(), int(names.size()));
}

// Ward's lobe: rho_d, rho_s, alpha.
inline void ward_sliders(ward::Material& m) {
  ImGui::SliderFloat("rho_d", &m.rho_d, 0.0f, 1.0f);
  ImGui::SliderFloat("rho_s", &m.rho_s, 0.0f, 1.0f);
  ImGui::SliderFloat("alpha", &m.alpha, ward::kMinAlpha, 1.0f, "%.4f", ImGuiSliderFlags_Logarithmic);
}

// Eq. 3's absorption and incident light, the ambient term and the base colour.
inline void light_sliders(ward::Material& m) {
  ImGui::SliderFloat("absorption a", &m.absorption, 0.0f, 1.0f);
  ImGui::SliderFloat("incident L_i", &m.incident, 0.0f, 4.0f);
  ImGui::SliderFloat("ambient", &m.ambient, 0.0f, 1.0f);
  ImGui::ColorEdit3("base colour", &m.base_color.x);
}

}  // namespace lucent::cli
