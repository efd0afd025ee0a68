// The Export workspace: pre-flight and the print packages of texture 1 and 2, and texture 1's
// package shown below the panel with the pre-flight's problem places marked on it (red: holes'
// edges, magenta: non-manifold edges, yellow: thin walls).
#include "app/workspaces/workspace.h"

#include <algorithm>
#include <cstdio>
#include <optional>

#include <GLFW/glfw3.h>

#include "app/viewer_keys.h"
#include "print/package.h"
#include "render/stimulus_file.h"

namespace lucent::cli::app {

namespace {

constexpr float kPanelHeight = 300.0f;

// A print package's mesh is Z up in millimetres; shown Y up (a quarter turn about x), like the bake.
glm::vec3 z_up_to_y_up(const glm::vec3& p) { return {p.x, p.z, -p.y}; }

class ExportWorkspace final : public Workspace {
 public:
  ExportWorkspace(Shared& s, float size_mm) : s_(s), size_mm_(size_mm) {}
  const char* name() const override { return "Export"; }

  bool key(int key) override {
    if (key == GLFW_KEY_E) {
      start_export();
      return true;
    }
    if (key == GLFW_KEY_LEFT || key == GLFW_KEY_RIGHT || key == GLFW_KEY_UP || key == GLFW_KEY_DOWN) {
      ward::Material unused;  // only the orbit keys here
      return apply_viewer_key(key, unused, az_, el_);
    }
    return false;
  }

  void drag(float dx, float dy) override {
    orbit_drag(dx, dy, az_, el_);
  }

  float panel_height(const Frame&) const override { return kPanelHeight; }

  void draw_view(const Frame& f) override {
    marks_.clear();
    std::filesystem::path glb;
    std::optional<print::PreflightReport> rep;
    {
      std::lock_guard<std::mutex> lock(s_.job.m);
      glb = glb_;
      rep = report_;
    }
    std::error_code ec;
    if (!glb.empty() && std::filesystem::exists(glb, ec) && glb != stim_key_) {
      load_model(glb, rep);
      stim_key_ = glb;
    }
    if (!stim_ || !rep) return;
    const int vh = std::max(1, f.height - int(kPanelHeight));
    stim_->spec.material = ward::Material{};
    stim_->spec.lighting = LightingPreset::Diffused;
    stim_->spec.azimuth_deg = az_;
    stim_->spec.elevation_deg = el_;
    stim_->spec.width = f.width;
    stim_->spec.height = vh;
    const StimulusScene sc = stim_->scene();
    glViewport(0, 0, f.width, vh);  // the bottom of the window: GL counts rows from there
    (void)s_.renderer.draw(sc, {f.width, vh}, 0.0f);
    glViewport(0, 0, f.width, f.height);
    auto mark = [&](const std::vector<print::Place>& places, ImU32 colour) {
      for (const print::Place& pl : places)
        if (std::optional<glm::vec2> px = sc.camera.to_pixels(z_up_to_y_up(pl.point_mm), f.width, vh))
          marks_.push_back({ImVec2(px->x, kPanelHeight + px->y), colour});
    };
    mark(rep->boundary_places, IM_COL32(255, 60, 60, 255));
    mark(rep->nonmanifold_places, IM_COL32(255, 60, 255, 255));
    mark(rep->thin_places, IM_COL32(255, 220, 0, 255));
  }

  void draw_panel(const Frame&) override {
    ImGui::InputFloat("longest side (mm)", &size_mm_);
    size_mm_ = std::clamp(size_mm_, 1.0f, 10000.0f);
    if (ImGui::Button("Pre-flight and export texture 1 and 2 (E)")) start_export();
    ImGui::TextUnformatted("Below: texture 1's package (arrows or mouse drag orbit); marked: red holes' edges, magenta "
                           "non-manifold edges, yellow thin walls");
    ImGui::BeginChild("preflight", ImVec2(0, 0), true);
    {
      std::lock_guard<std::mutex> lock(s_.job.m);
      ImGui::TextUnformatted(preflight_text_.empty() ? "(no export yet)" : preflight_text_.c_str());
    }
    ImGui::EndChild();
  }

  void draw_overlay(const Frame&) override {
    for (const auto& [at, colour] : marks_) {
      ImGui::GetForegroundDrawList()->AddCircle(at, 9.0f, colour, 16, 2.5f);
      ImGui::GetForegroundDrawList()->AddCircleFilled(at, 3.0f, colour);
    }
  }

 private:
  void start_export() {
    s_.job.start("export", [this, size_mm = size_mm_]() -> Status {
      print::ExportOptions eo;
      eo.size_mm = size_mm;
      eo.overwrite = true;
      eo.force = true;  // the report shows what is wrong; the package is written either way
      std::string text;
      std::optional<print::PreflightReport> report1;
      std::filesystem::path glb1;
      for (const char* t : {"texture1.png", "texture2.png"}) {
        Result<print::ExportInput> in = print::load_export_input(s_.out / "bake", s_.out / "textures" / t);
        if (!in) return in.error();
        Result<print::ExportResult> r = print::export_package(*in, eo, s_.out / "export");
        if (!r) return r.error();
        text += print::format_preflight_text(r->preflight, r->folder.filename().string()) + "\n";
        if (!report1) {
          report1 = r->preflight;
          for (const std::string& f : r->files)
            if (std::filesystem::path(f).extension() == ".glb") glb1 = r->folder / f;
        }
      }
      std::lock_guard<std::mutex> lock(s_.job.m);
      preflight_text_ = text;
      report_ = report1;
      glb_ = glb1;
      return {};
    });
  }

  void load_model(const std::filesystem::path& glb, const std::optional<print::PreflightReport>& rep) {
    StimulusSpec spec;
    spec.mesh = glb;
    spec.flip_inward = false;
    std::error_code ec;
    if (std::filesystem::exists(s_.out / "textures" / "texture1.png", ec)) spec.texture = s_.out / "textures" / "texture1.png";
    Result<LoadedStimulus> l = load_stimulus_files(spec);
    if (!l) return;
    Mesh turned = *l->mesh;
    for (glm::vec3& p : turned.positions) p = z_up_to_y_up(p);
    for (glm::vec3& n : turned.normals) n = z_up_to_y_up(n);
    l->mesh = std::make_shared<const Mesh>(std::move(turned));
    stim_ = std::move(l).value();
    if (rep)
      std::printf("lucent app: export view: texture 1's package, %zu problem places marked (%zu at holes' edges, "
                  "%zu non-manifold, %zu thin walls)\n",
                  rep->boundary_places.size() + rep->nonmanifold_places.size() + rep->thin_places.size(),
                  rep->boundary_places.size(), rep->nonmanifold_places.size(), rep->thin_places.size());
    std::fflush(stdout);
  }

  Shared& s_;
  float size_mm_;
  float az_ = 20, el_ = 25;
  // Written by the export job under the job's mutex.
  std::string preflight_text_;
  std::optional<print::PreflightReport> report_;
  std::filesystem::path glb_;
  std::optional<LoadedStimulus> stim_;
  std::filesystem::path stim_key_;
  std::vector<std::pair<ImVec2, ImU32>> marks_;
};

}  // namespace

std::unique_ptr<Workspace> make_export_workspace(Shared& s, float size_mm) { return std::make_unique<ExportWorkspace>(s, size_mm); }

}  // namespace lucent::cli::app
