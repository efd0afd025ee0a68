// The Bake & textures workspace: the AO bake, the 28 candidates with texture 1 and 2, a stimulus
// set, and the experimenter's override of the metric's choice (textures/override.h).
#include "app/workspaces/workspace.h"
#include "core/resources.h"

#include <algorithm>
#include <cstdio>

#include <GLFW/glfw3.h>

#include "app/textures_run.h"
#include "bake/baker.h"
#include "study/stages.h"
#include "study/stimulus_set.h"
#include "textures/override.h"

namespace lucent::cli::app {

namespace {

class BakeWorkspace final : public Workspace {
 public:
  BakeWorkspace(Shared& s, const Args& args, int resolution, int samples) : s_(s), res_(resolution), samples_(samples) {
    std::snprintf(mesh_path_, sizeof mesh_path_, "%s", args.value_or("mesh", "").c_str());
    std::snprintf(set_path_, sizeof set_path_, "%s", find_resource(args.text("set")).c_str());
  }
  const char* name() const override { return "Bake & textures"; }

  bool key(int key) override {
    if (key == GLFW_KEY_B) start_bake();
    else if (key == GLFW_KEY_T) start_textures();
    else if (key == GLFW_KEY_U) start_set();
    else return false;
    return true;
  }

  void draw_panel(const Frame& f) override {
    ImGui::InputText("mesh (empty: the default scene)", mesh_path_, sizeof mesh_path_);
    ImGui::InputInt("resolution", &res_);
    ImGui::InputInt("samples", &samples_);
    res_ = std::clamp(res_, 16, 16384);
    samples_ = std::clamp(samples_, 1, 1 << 20);
    ImGui::SliderFloat("denoise (sigma, texels; 0: off)", &denoise_, 0.0f, 2.0f, "%.2f");
    if (ImGui::Button("Bake (B)")) start_bake();
    ImGui::SameLine();
    ImGui::InputText("environment (.hdr, empty: procedural)", env_path_, sizeof env_path_);
    if (ImGui::Button("Textures: the 28 candidates, texture 1 and 2 (T)")) start_textures();
    ImGui::InputText("stimulus set (.toml)", set_path_, sizeof set_path_);
    ImGui::SameLine();
    if (ImGui::Button("Build the set (U)")) start_set();
    std::filesystem::path sd;
    {
      std::lock_guard<std::mutex> lock(s_.job.m);
      sd = set_dir_;
    }
    if (!sd.empty()) {
      ImGui::Text("stimulus set in %s (manifest.json, index.html):", sd.c_str());
      overview_pic_.show(sd / "overview.png", float(f.width) - 20);
    }
    ImGui::Columns(2, nullptr, false);
    ImGui::TextUnformatted("AO texture");
    ao_pic_.show(s_.out / "bake" / "ao.png", 380);
    ImGui::NextColumn();
    ImGui::TextUnformatted("Candidates (orange: texture 1, cyan: texture 2)");
    sheet_pic_.show(s_.out / "textures" / "contact_sheet.png", float(f.width) * 0.55f);
    ImGui::Columns(1);
    override_controls();
  }

 private:
  void start_bake() {
    s_.job.start("bake", [this, mesh = std::string(mesh_path_), res = res_, samples = samples_, denoise = denoise_]() -> Status {
      study::MeshSource source;
      if (!mesh.empty()) source.mesh = mesh;
      Result<study::LoadedMesh> m = study::load_mesh(source);
      if (!m) return m.error();
      bake::BakeOptions bo;
      bo.resolution = res;
      bo.samples = samples;
      bo.denoise = denoise;
      return study::write_staged(s_.out / "bake", true, [&](const std::filesystem::path& dir) -> Status {
        Result<bake::BakeResult> b = study::bake_stage(std::move(m->mesh), bo, dir, source.name(), control());
        return b ? Status{} : Status(b.error());
      });
    });
  }

  // The job's progress and cancel, for a stage.
  study::StageControl control() {
    return {[this](const char* p, double f) { s_.job.progress(p, f); }, &s_.job.cancel};
  }

  // The calls `lucent textures` makes, with the job's progress and cancel.
  void start_textures() {
    s_.job.start("textures", [this, env = std::string(env_path_)]() -> Status {
      Args targs;  // lucent textures' defaults, with the workspace's environment
      targs.options_ = &command("textures").options;
      if (!env.empty()) targs.values_["env"] = env;
      Result<TextureSetup> setup = texture_setup_from_args(targs);
      if (!setup) return setup.error();
      Result<textures::SelectionInput> in = textures::load_selection_input(s_.out / "bake", std::nullopt);
      if (!in) return in.error();
      return study::write_staged(s_.out / "textures", true, [&](const std::filesystem::path& dir) -> Status {
        Result<textures::SelectionResult> r = study::textures_stage(*in, setup->options, setup->env, setup->info, dir, control());
        return r ? Status{} : Status(r.error());
      });
    });
  }

  // The calls `lucent stimuli build` makes, with the job's progress and cancel.
  void start_set() {
    s_.job.start("stimulus set", [this, file = std::string(set_path_)]() -> Status {
      Result<study::SetSpec> set = study::load_set(file, std::nullopt);
      if (!set) return set.error();
      const std::filesystem::path dir = s_.out / "sets" / set->name;
      study::BuildControl control;
      control.progress = [this](const std::string& what, double f) { s_.job.progress(what.c_str(), f); };
      control.cancel = &s_.job.cancel;
      control.log = [](const std::string& line) {  // the app's log
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
      };
      const study::BuildSummary sum = study::build_set(*set, dir, control);
      {
        std::lock_guard<std::mutex> lock(s_.job.m);
        set_dir_ = dir;
      }
      if (!sum.failures.empty())
        return Error::runtime(std::to_string(sum.failures.size()) + " stage(s) failed, first: " + sum.failures.front());
      return {};
    });
  }

  // Any candidate as texture 1 or 2; the names are read again when scores.csv changes.
  void override_controls() {
    const std::filesystem::path dir = s_.out / "textures";
    std::error_code ec;
    const std::filesystem::path scores = dir / "scores.csv";
    if (std::filesystem::exists(scores, ec) && std::filesystem::last_write_time(scores, ec) != scores_stamp_) {
      scores_stamp_ = std::filesystem::last_write_time(scores, ec);
      Result<std::vector<std::string>> names = textures::candidate_names(dir);
      candidates_ = names ? std::move(names).value() : std::vector<std::string>{};
    }
    for (int k = 0; k < 2 && !candidates_.empty(); ++k) {
      ImGui::PushID(k);
      std::vector<const char*> names;
      for (const std::string& c : candidates_) names.push_back(c.c_str());
      ImGui::SetNextItemWidth(160);
      ImGui::Combo("", &override_pick_[k], names.data(), int(names.size()));
      ImGui::SameLine();
      char label[64];
      std::snprintf(label, sizeof label, "use as texture %d (recorded)", k + 1);
      if (ImGui::Button(label) && override_pick_[k] >= 0) {
        const std::string name = candidates_[size_t(override_pick_[k])];
        const Status st = textures::override_texture(dir, k + 1, name);
        s_.job.set_result(st ? "texture" + std::to_string(k + 1) + ".png is now " + name + " (recorded in override.json)"
                             : st.error().message);
      }
      ImGui::PopID();
    }
  }

  Shared& s_;
  char mesh_path_[1024] = {0}, env_path_[1024] = {0}, set_path_[1024] = {0};
  int res_, samples_;
  float denoise_ = bake::BakeOptions{}.denoise;  // the bake's denoiser, sigma in texels
  std::filesystem::path set_dir_;                // the last set built here (guarded by the job's mutex)
  Picture ao_pic_, sheet_pic_, overview_pic_;
  int override_pick_[2] = {-1, -1};
  std::vector<std::string> candidates_;  // names from scores.csv
  std::filesystem::file_time_type scores_stamp_{};
};

}  // namespace

std::unique_ptr<Workspace> make_bake_workspace(Shared& s, const Args& args, int resolution, int samples) {
  return std::make_unique<BakeWorkspace>(s, args, resolution, samples);
}

}  // namespace lucent::cli::app
