// The Stimulus workspace: the translucency shader on the current bake (or the default scene),
// with the keys of `lucent view`, and a progressive path-traced reference of what it shows.
#include "app/workspaces/workspace.h"

#include <algorithm>
#include <optional>

#include <GLFW/glfw3.h>

#include "app/gl_image.h"
#include "app/material_panel.h"
#include "app/viewer_keys.h"
#include "core/check.h"
#include "pathtrace/stimulus_reference.h"
#include "render/medium.h"
#include "render/stimulus_file.h"

namespace lucent::cli::app {

namespace {

constexpr float kPanelHeight = 300.0f;

const char* kStimulusKeys =
    "Q/A rho_d up/down   W/S rho_s up/down   E/D alpha up/down (x1.25)   M mode   L lighting   N texture   "
    "arrows or mouse drag: orbit   G path-traced reference (C cancels)";

class StimulusWorkspace final : public Workspace {
 public:
  explicit StimulusWorkspace(Shared& s) : s_(s) {}
  const char* name() const override { return "Stimulus"; }

  bool key(int key) override {
    if (apply_viewer_key(key, material_, azimuth_, elevation_)) return true;
    if (key == GLFW_KEY_L) lighting_ = (lighting_ + 1) % int(lighting_presets().size());
    else if (key == GLFW_KEY_G) start_reference();
    else if (key == GLFW_KEY_N) preview_ = (preview_ + 1) % 4;
    else return false;
    return true;
  }

  void drag(float dx, float dy) override {
    orbit_drag(dx, dy, azimuth_, elevation_);
  }

  float panel_height(const Frame&) const override { return kPanelHeight; }

  // The stimulus below the panel: the bake's mesh (or the default scene) with the chosen texture.
  void draw_view(const Frame& f) override {
    std::error_code ec;
    const std::filesystem::path& out = s_.out;
    const bool baked = std::filesystem::exists(out / "bake" / "mesh.glb", ec);
    const std::string key = std::to_string(baked) + std::to_string(preview_);
    if (!stim_ || key != stim_key_) {
      StimulusSpec spec;
      if (baked) spec.mesh = out / "bake" / "mesh.glb";
      const std::filesystem::path texture = out / "textures" / ("texture" + std::to_string(preview_) + ".png");
      if (baked && preview_ == 3) spec.texture = out / "bake" / "ao.png";
      else if (baked && preview_ > 0 && std::filesystem::exists(texture, ec)) spec.texture = texture;
      Result<LoadedStimulus> l = load_stimulus_files(spec);
      if (l) stim_ = std::move(l).value();
      stim_key_ = key;
    }
    if (!stim_) return;
    StimulusSpec& spec = stim_->spec;
    spec.material = material_;
    spec.lighting = lighting_presets()[size_t(lighting_)].preset;
    spec.light_direction = light_direction_;
    spec.azimuth_deg = azimuth_;
    spec.elevation_deg = elevation_;
    // The translucent mode sees the medium the reference will trace.
    spec.medium = LUCENT_VALUE(medium_preset(medium_presets()[size_t(medium_pick_)].name));
    const int vh = std::max(1, f.height - int(kPanelHeight));
    spec.width = f.width;
    spec.height = vh;
    glViewport(0, 0, f.width, vh);
    (void)s_.renderer.draw(stim_->scene(), {f.width, vh}, exposure_);
    glViewport(0, 0, f.width, f.height);
  }

  void draw_panel(const Frame&) override {
    ImGui::TextUnformatted("The translucency shader on the current bake (or the default scene)");
    ImGui::TextUnformatted(kStimulusKeys);
    mode_and_lighting_controls(material_, lighting_, 200);
    ImGui::SameLine();
    const char* tex[] = {"none", "texture 1", "texture 2", "the AO texture"};
    ImGui::SetNextItemWidth(200);
    ImGui::Combo("texture", &preview_, tex, 4);
    ImGui::Columns(3, nullptr, false);
    ward_sliders(material_);
    ImGui::NextColumn();
    light_sliders(material_);
    ImGui::NextColumn();
    ImGui::SliderFloat("azimuth", &azimuth_, -180.0f, 180.0f);
    ImGui::SliderFloat("elevation", &elevation_, -85.0f, 85.0f);
    ImGui::SliderFloat("exposure (EV)", &exposure_, -6.0f, 6.0f);
    if (lighting_presets()[size_t(lighting_)].preset == LightingPreset::Directional)
      ImGui::SliderFloat3("light direction", &light_direction_.x, -1.0f, 1.0f);
    ImGui::Columns(1);
    std::vector<const char*> media;
    for (const MediumPreset& mp : medium_presets()) media.push_back(mp.name);
    ImGui::SetNextItemWidth(200);
    ImGui::Combo("medium", &medium_pick_, media.data(), int(media.size()));
    ImGui::SameLine();
    if (ImGui::Button("Path-traced reference (G)")) start_reference();
  }

  // The reference beside the real-time view, bottom right.
  void draw_overlay(const Frame& f) override {
    {
      std::lock_guard<std::mutex> lock(ref_.m);
      if (ref_.version != ref_shown_ && !ref_.display.empty()) {
        ref_texture_ = upload_image(ref_.display, ref_texture_);
        ref_w_ = ref_.display.width;
        ref_h_ = ref_.display.height;
        ref_shown_ = ref_.version;
      }
    }
    if (!ref_texture_) return;
    ImGui::SetNextWindowPos(ImVec2(float(f.width) - 10.0f, float(f.height) - 10.0f), ImGuiCond_Always, ImVec2(1.0f, 1.0f));
    ImGui::Begin("Path-traced reference", nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse);
    {
      std::lock_guard<std::mutex> lock(ref_.m);
      ImGui::Text("%s: %d spp, noise %.4f", ref_.label.c_str(), ref_.spp, ref_.noise);
    }
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(ref_texture_)), ImVec2(float(ref_w_), float(ref_h_)));
    ImGui::End();
  }

 private:
  // Rendered in passes on the job thread, each finished pass published for the window to show.
  void start_reference() {
    if (!stim_ || s_.job.running) return;
    LoadedStimulus copy = *stim_;
    copy.spec.width = 320;
    copy.spec.height = std::max(16, int(320.0f * float(stim_->spec.height) / float(std::max(1, stim_->spec.width))));
    copy.spec.medium = LUCENT_VALUE(medium_preset(medium_presets()[size_t(medium_pick_)].name));
    const float ev = exposure_;
    s_.job.start("reference", [this, copy, ev]() -> Status {
      Result<pathtrace::StimulusReference> ref = pathtrace::make_stimulus_reference(copy);
      if (!ref) return ref.error();
      Result<std::unique_ptr<pathtrace::PathTracer>> pt =
          pathtrace::PathTracer::build(ref->scene, ref->options, copy.spec.mesh ? copy.spec.mesh->string() : "the default scene");
      if (!pt) return pt.error();
      pathtrace::Accumulator acc(copy.spec.width, copy.spec.height);
      const int total = 1024;
      for (int done = 0, pass = 1; done < total; done += pass, pass = std::min(pass * 2, 64)) {
        pathtrace::Control ctl;
        ctl.cancel = &s_.job.cancel;
        ctl.progress = [&](double fr) { s_.job.progress("reference", (done + fr * pass) / total); };
        if (Status st = (*pt)->render(acc, done, pass, ctl); !st)
          return Error::runtime("stopped at " + std::to_string(acc.samples) + " spp");
        Image rgb = display_rgb(acc.image(), ev);
        std::lock_guard<std::mutex> lock(ref_.m);
        ref_.display = std::move(rgb);
        ref_.spp = acc.samples;
        ref_.noise = acc.noise();
        ref_.label = copy.spec.medium->preset + ", " + preset_name(copy.spec.lighting);
        ++ref_.version;
      }
      return {};
    });
  }

  Shared& s_;
  std::optional<LoadedStimulus> stim_;
  std::string stim_key_;
  ward::Material material_;
  int lighting_ = 0, preview_ = 0;  // preview: 0 none, 1 texture 1, 2 texture 2, 3 the AO texture
  float azimuth_ = 20, elevation_ = 15, exposure_ = 0;
  glm::vec3 light_direction_{0.3f, 1.0f, 0.4f};
  int medium_pick_ = 0;
  struct {
    std::mutex m;
    Image display;  // RGB, display-encoded
    int version = 0, spp = 0;
    double noise = 0;
    std::string label;
  } ref_;
  GLuint ref_texture_ = 0;
  int ref_shown_ = -1, ref_w_ = 0, ref_h_ = 0;
};

}  // namespace

std::unique_ptr<Workspace> make_stimulus_workspace(Shared& s) { return std::make_unique<StimulusWorkspace>(s); }

}  // namespace lucent::cli::app
