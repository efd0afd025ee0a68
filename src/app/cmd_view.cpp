// `lucent view`: the real-time stimulus viewer (GLFW window, Dear ImGui), a thin shell over the
// stimulus renderer. Parameters change by sliders and by keys (listed in the window).
#include "render/gl.h"  // core-profile prototypes first; GLFW must not pull in GL/gl.h
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <vector>

#include "app/cli.h"
#include "app/key_queue.h"
#include "app/material_panel.h"
#include "app/viewer_keys.h"
#include "app/scene_input.h"
#include "core/atomic_file.h"
#include "render/gl_context.h"

namespace lucent::cli {

namespace {

struct KeyHelp {
  const char* keys;
  const char* what;
};
// The keys, as shown on screen. The paper changes reversed diffuse reflectance, specular
// reflectance and roughness by keyboard; these are those three, and the rest of the scene.
constexpr KeyHelp kKeys[] = {
    {"Q / A", "rho_d up / down (0.05)"},       {"W / S", "rho_s up / down (0.02)"},
    {"E / D", "alpha up / down (x1.25)"},      {"M", "mode: opaque -> reversed -> translucent"},
    {"L", "next lighting preset"},             {"arrows", "orbit the camera"},
    {"mesh / texture", "type paths, then load"},
    {"mouse drag", "orbit the camera"},        {"P", "screenshot (the stimulus, without the UI)"},
    {"Esc", "quit"},
};


}  // namespace

int run_view(const Args& args) {
  Result<std::vector<StimulusSpec>> specs = stimuli_from_args(args);
  if (!specs) return report(specs.error());
  if (specs->size() != 1) return report(Error::bad_input("lucent view shows one stimulus or mesh at a time"));
  Result<LoadedStimulus> loaded = load_stimulus_files(specs->front());
  if (!loaded) return report(loaded.error());
  LoadedStimulus stim = std::move(loaded).value();
  const std::filesystem::path shots = args.text("screenshot-dir");
  Result<long> max_frames = args.integer("frames", 0, 100000000);
  if (!max_frames) return report(max_frames.error());

  Result<std::unique_ptr<GlWindow>> win = create_window(stim.spec.width, stim.spec.height, "Lucent - " + stim.spec.name);
  if (!win) return report(win.error());
  GlWindow& window = **win;
  glfwSwapInterval(1);

  install_key_queue(window.handle());  // before ImGui, which chains to it
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini left in the working folder
  ImGui_ImplGlfw_InitForOpenGL(window.handle(), true);
  ImGui_ImplOpenGL3_Init("#version 330");

  StimulusRenderer renderer;
  ward::Material& m = stim.spec.material;
  float az = stim.spec.azimuth_deg, el = stim.spec.elevation_deg;
  int preset_index = 0;
  for (int i = 0; i < 5; ++i)
    if (lighting_presets()[size_t(i)].preset == stim.spec.lighting) preset_index = i;
  int shot = 0;
  char mesh_path[1024] = {0}, texture_path[1024] = {0};
  if (stim.spec.mesh) std::snprintf(mesh_path, sizeof mesh_path, "%s", stim.spec.mesh->c_str());
  if (stim.spec.texture) std::snprintf(texture_path, sizeof texture_path, "%s", stim.spec.texture->c_str());
  double frame_ms = 0.0;
  std::string status;
  long frames = 0;

  while (!window.should_close()) {
    const auto t0 = std::chrono::steady_clock::now();
    window.poll_events();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    const ImGuiIO& io = ImGui::GetIO();
    bool screenshot = false;
    const std::vector<int> keys = take_keys();
    // One key at a time: a screenshot key takes the picture of the state the keys before it made.
    bool stop_after_shot = false;
    for (size_t k = 0; k < keys.size() && !io.WantCaptureKeyboard && !stop_after_shot; ++k) {
      if (apply_viewer_key(keys[k], m, az, el)) continue;
      switch (keys[k]) {
        case GLFW_KEY_L: preset_index = (preset_index + 1) % int(lighting_presets().size()); break;
        case GLFW_KEY_P:
          screenshot = true;
          stop_after_shot = true;
          push_back_keys(std::vector<int>(keys.begin() + long(k) + 1, keys.end()));  // the rest: next frame
          break;
        case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(window.handle(), GLFW_TRUE); break;
        default: break;
      }
    }
    if (!io.WantCaptureMouse && ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
      orbit_drag(io.MouseDelta.x, io.MouseDelta.y, az, el);
    }

    ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
    ImGui::SetNextWindowBgAlpha(0.75f);
    ImGui::Begin("Stimulus", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
    mode_and_lighting_controls(m, preset_index);
    ward_sliders(m);
    light_sliders(m);
    ImGui::SliderFloat("exposure (EV)", &stim.spec.exposure, -6.0f, 6.0f);
    if (ImGui::Button("screenshot (P)")) screenshot = true;
    ImGui::Separator();
    // Load another mesh or print texture (the stimulus keeps its material and lighting).
    ImGui::InputText("mesh", mesh_path, sizeof mesh_path);
    ImGui::InputText("texture", texture_path, sizeof texture_path);
    if (ImGui::Button("load")) {
      StimulusSpec next = stim.spec;
      next.mesh = mesh_path[0] ? std::optional<std::filesystem::path>(mesh_path) : std::nullopt;
      next.texture = texture_path[0] ? std::optional<std::filesystem::path>(texture_path) : std::nullopt;
      Result<LoadedStimulus> l = load_stimulus_files(next);
      if (l) {
        stim = std::move(l).value();
        status = "loaded " + (next.mesh ? next.mesh->string() : std::string("the default scene")) +
                 (next.texture ? " with " + next.texture->string() : std::string());
      } else {
        status = l.error().message;  // the old stimulus stays on screen
      }
      std::cout << "view: " << status << std::endl;
    }
    ImGui::Separator();
    ImGui::Text("frame %.2f ms   variant %s", frame_ms,
                effects_for(m, stim.scene().lighting, stim.texture.has_value()).name().c_str());
    ImGui::Separator();
    for (const KeyHelp& k : kKeys) ImGui::Text("%-11s %s", k.keys, k.what);
    if (!status.empty()) ImGui::TextWrapped("%s", status.c_str());
    ImGui::End();

    stim.spec.lighting = lighting_presets()[size_t(preset_index)].preset;
    stim.spec.azimuth_deg = az;
    stim.spec.elevation_deg = el;
    int fw = 0, fh = 0;
    window.framebuffer_size(fw, fh);
    if (fw > 0 && fh > 0) {
      stim.spec.width = fw;
      stim.spec.height = fh;
    }
    StimulusScene scene = stim.scene();
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, fw, fh);
    const float bg = srgb_encode(stim.spec.background.r * std::exp2(stim.spec.exposure));
    glClearColor(bg, srgb_encode(stim.spec.background.g * std::exp2(stim.spec.exposure)),
                 srgb_encode(stim.spec.background.b * std::exp2(stim.spec.exposure)), 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    if (Status s = renderer.draw(scene, {fw, fh}, stim.spec.exposure); !s) {
      std::cerr << "lucent view: " << s.error().message << "\n";
      break;
    }
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    window.swap_buffers();

    if (screenshot) {
      char name[64];
      std::snprintf(name, sizeof name, "view-%03d.png", shot++);
      const std::filesystem::path file = shots / name;
      Status s = ensure_directory(shots);
      if (s) s = render_stimulus_to_file(renderer, stim, file);
      status = s ? "saved " + file.string() : s.error().message;
      std::cout << (s ? "screenshot: " + file.string() : "lucent view: " + s.error().message) << std::endl;
    }
    frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (*max_frames > 0 && ++frames >= *max_frames) break;
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  return kOk;
}

}  // namespace lucent::cli
