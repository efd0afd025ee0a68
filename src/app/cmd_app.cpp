// `lucent app` (and `lucent` with no arguments on a display): one window for the whole workflow.
// Each workspace is a thin shell over the library calls the commands make; long work runs on a
// worker thread with progress and cancel, and writes its outputs whole or not at all.
#include "render/gl.h"

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/gl_image.h"
#include "app/key_queue.h"
#include "app/scene_input.h"
#include "app/textures_run.h"
#include "analysis/report.h"
#include "analysis/tables.h"
#include "bake/baker.h"
#include "core/atomic_file.h"
#include "core/default_scene.h"
#include "io/image_io.h"
#include "io/mesh_import.h"
#include "print/package.h"
#include "render/gl_context.h"

namespace lucent::cli {

namespace {

using Clock = std::chrono::steady_clock;

// One piece of long work on a worker thread.
struct Job {
  std::thread thread;
  std::atomic<bool> running{false}, cancel{false};
  std::atomic<double> fraction{0};
  std::mutex m;
  std::string phase, result;  // result: the last outcome, for the panel
  void start(const std::string& name, std::function<Status()> work) {
    if (running) return;
    if (thread.joinable()) thread.join();
    cancel = false;
    fraction = 0;
    running = true;
    {
      std::lock_guard<std::mutex> lock(m);
      phase = name;
      result.clear();
    }
    thread = std::thread([this, name, work = std::move(work)] {
      // Below the UI thread: the threads this one starts (the AO and candidate workers) inherit the
      // nice value, so the window keeps its frames while the work takes the rest of the cores.
      setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
      const auto t0 = Clock::now();
      Status s = work();
      std::lock_guard<std::mutex> lock(m);
      char buf[64];
      std::snprintf(buf, sizeof buf, " (%.1f s)", std::chrono::duration<double>(Clock::now() - t0).count());
      result = s ? name + ": done" + buf : name + ": " + s.error().message;
      std::printf("lucent app: %s\n", result.c_str());  // the log of what the window showed
      std::fflush(stdout);
      running = false;
    });
  }
  void progress(const char* p, double f) {
    std::lock_guard<std::mutex> lock(m);
    phase = p;
    fraction = f;
  }
  ~Job() {
    cancel = true;
    if (thread.joinable()) thread.join();
  }
};

// An image shown in a panel (uploaded when its file changes).
struct Picture {
  std::filesystem::path file;
  std::filesystem::file_time_type stamp{};
  GLuint texture = 0;
  int w = 0, h = 0;
  void show(const std::filesystem::path& f, float max_w) {
    std::error_code ec;
    if (!std::filesystem::exists(f, ec)) {
      ImGui::TextDisabled("(%s not made yet)", f.filename().c_str());
      return;
    }
    const auto t = std::filesystem::last_write_time(f, ec);
    if (f != file || t != stamp) {
      Result<Image> img = read_image(f);
      if (!img) return;
      texture = upload_image(*img, texture);
      w = img->width;
      h = img->height;
      file = f;
      stamp = t;
    }
    const float s = std::min(1.0f, max_w / float(std::max(1, w)));
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(texture)), ImVec2(float(w) * s, float(h) * s));
  }
};

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

const char* kWorkspaces[] = {"Stimulus", "Bake & textures", "Export", "Sessions", "Results"};

}  // namespace

int run_app(const Args& args) {
  const std::filesystem::path out = args.value_or("out", "results/app");
  Result<long> bake_res = args.integer("bake-res", 1024, 16, 16384), bake_samples = args.integer("bake-samples", 128, 1, 1 << 20),
               max_frames = args.integer("frames", 0, 0, 100000000);
  for (auto* r : {&bake_res, &bake_samples, &max_frames})
    if (!*r) return report(r->error());
  if (Status s = ensure_directory(out); !s) return report(s.error());
  Result<std::unique_ptr<GlWindow>> win = create_window(1280, 800, "Lucent");
  if (!win) return report(win.error());
  GlWindow& window = **win;
  glfwSwapInterval(1);
  install_key_queue(window.handle());
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui_ImplGlfw_InitForOpenGL(window.handle(), true);
  ImGui_ImplOpenGL3_Init("#version 330");

  int workspace = 0, wanted = -1;
  char mesh_path[1024] = {0}, env_path[1024] = {0}, protocol_path[1024] = {0}, db_path[1024] = {0},
       participant[128] = {0};
  std::snprintf(mesh_path, sizeof mesh_path, "%s", args.value_or("mesh", "").c_str());
  std::snprintf(protocol_path, sizeof protocol_path, "%s", args.value_or("protocol", "protocols/printed-texture-study.toml").c_str());
  std::snprintf(db_path, sizeof db_path, "%s", args.value_or("db", (out / "sessions.db").string()).c_str());
  std::snprintf(participant, sizeof participant, "%s", args.value_or("participant", "p01").c_str());
  int res = int(*bake_res), samples = int(*bake_samples);
  float size_mm = 100;
  Job job;
  Picture ao_pic, sheet_pic, plot_pic;
  std::string preflight_text, tables_text, session_status;
  int preview = 0;  // 0 none, 1 texture1, 2 texture2, 3 the AO texture itself
  bool fullscreen = false;
  int override_pick[2] = {-1, -1};
  std::vector<std::string> candidates;  // names from scores.csv
  std::filesystem::file_time_type scores_stamp{};
  StimulusRenderer renderer;
  std::optional<LoadedStimulus> stim;
  std::string stim_key;
  ward::Material material;
  int lighting = 0;
  const LightingPreset presets[] = {LightingPreset::Diffused, LightingPreset::Top, LightingPreset::Front, LightingPreset::Back};
  double worst_ms_busy = 0, worst_ms_idle = 0;
  long frames = 0, busy_frames = 0;
  pid_t session_pid = -1;
  int shot = 0;

  auto start_bake = [&] {
    job.start("bake", [&, mesh = std::string(mesh_path), res, samples]() -> Status {
      Mesh m;
      std::string source = "default scene";
      if (mesh.empty()) {
        m = make_default_scene();
      } else {
        Result<ImportedMesh> im = import_mesh(mesh, {.flip_inward = true});
        if (!im) return im.error();
        m = std::move(im->mesh);
        source = mesh;
      }
      bake::BakeOptions bo;
      bo.resolution = res;
      bo.samples = samples;
      bo.cancel = &job.cancel;
      bo.progress = [&](const char* p, double f) { job.progress(p, f); };
      Result<bake::BakeResult> b = bake::bake_ao(std::move(m), bo);
      if (!b) return b.error();
      Result<StagedFolder> staged = StagedFolder::begin(out / "bake", true);
      if (!staged) return staged.error();
      if (Status s = bake::write_bake(*b, bo, staged->dir(), source); !s) return s;
      return staged->commit();
    });
  };
  auto start_textures = [&] {
    job.start("textures", [&, env = std::string(env_path)]() -> Status {
      Args targs;
      if (!env.empty()) targs.values_["env"] = env;
      Result<TextureSetup> setup = texture_setup_from_args(targs);
      if (!setup) return setup.error();
      setup->options.cancel = &job.cancel;
      Result<textures::SelectionInput> in = textures::load_selection_input(out / "bake", std::nullopt);
      if (!in) return in.error();
      Result<StagedFolder> staged = StagedFolder::begin(out / "textures", true);
      if (!staged) return staged.error();
      Result<std::unique_ptr<bake::RayScene>> scene = bake::RayScene::build(in->mesh);
      if (!scene) return scene.error();
      textures::SelectionOptions o = setup->options;
      o.progress = [&](const char* p, double f) { job.progress(p, f); };
      Result<textures::SelectionResult> r = textures::select_textures(**scene, in->mesh, in->ao, in->ao_source, setup->env, o);
      if (!r) return r.error();
      textures::PackageInfo info = setup->info;
      info.mesh_source = in->mesh_source;
      info.ao_source = in->ao_source;
      if (Status s = textures::write_selection(*r, in->ao, o, info, staged->dir()); !s) return s;
      return staged->commit();
    });
  };
  auto start_export = [&] {
    job.start("export", [&, size_mm]() -> Status {
      print::ExportOptions eo;
      eo.size_mm = size_mm;
      eo.overwrite = true;
      eo.force = true;  // the report shows what is wrong; the package is written either way
      std::string text;
      for (const char* t : {"texture1.png", "texture2.png"}) {
        Result<print::ExportInput> in = print::load_export_input(out / "bake", out / "textures" / t);
        if (!in) return in.error();
        Result<print::ExportResult> r = print::export_package(*in, eo, out / "export");
        if (!r) return r.error();
        text += read_text(r->folder / "preflight.txt") + "\n";
      }
      std::lock_guard<std::mutex> lock(job.m);
      preflight_text = text;
      return {};
    });
  };
  auto start_tables = [&] {
    job.start("tables", [&, db = std::string(db_path)]() -> Status {
      // The calls `lucent tables` makes: analyse the database, write the Markdown and the plots.
      Result<analysis::Analysis> a = analysis::analyze(db);
      if (!a) return a.error();
      Result<std::vector<std::filesystem::path>> files = analysis::write_report(*a, {"md", "plots"}, out / "tables", db);
      if (!files) return files.error();
      std::lock_guard<std::mutex> lock(job.m);
      tables_text = analysis::tables_markdown(*a);
      return {};
    });
  };
  auto start_session = [&] {
    std::error_code ec;
    const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec) return;
    const pid_t pid = fork();
    if (pid == 0) {
      if (fullscreen)
        execl(self.c_str(), self.c_str(), "session", protocol_path, "--participant", participant, "--db", db_path,
              "--fullscreen", static_cast<char*>(nullptr));
      else
        execl(self.c_str(), self.c_str(), "session", protocol_path, "--participant", participant, "--db", db_path,
              static_cast<char*>(nullptr));
      _exit(127);
    }
    session_pid = pid;
    session_status = std::string("session of ") + participant + " running in its own window (the participant's view)";
  };

  while (!window.should_close()) {
    const auto t0 = Clock::now();
    window.poll_events();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    const ImGuiIO& io = ImGui::GetIO();
    bool screenshot = false;
    for (int key : take_keys()) {
      if (io.WantTextInput) break;
      if (key >= GLFW_KEY_F1 && key <= GLFW_KEY_F5) workspace = wanted = key - GLFW_KEY_F1;  // the keys after it see it
      else if (key == GLFW_KEY_B && workspace == 1) start_bake();
      else if (key == GLFW_KEY_T && workspace == 1) start_textures();
      else if (key == GLFW_KEY_C) job.cancel = true;
      else if (key == GLFW_KEY_E && workspace == 2) start_export();
      else if (key == GLFW_KEY_S && workspace == 3 && session_pid < 0) start_session();
      else if (key == GLFW_KEY_R && workspace == 4) start_tables();
      else if (key == GLFW_KEY_M && workspace == 0) material.mode = material.mode == ward::Mode::Reversed ? ward::Mode::Opaque : ward::Mode::Reversed;
      else if (key == GLFW_KEY_L && workspace == 0) lighting = (lighting + 1) % 4;
      else if (key == GLFW_KEY_N && workspace == 0) preview = (preview + 1) % 4;
      else if (key == GLFW_KEY_P) screenshot = true;
      else if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(window.handle(), GLFW_TRUE);
    }
    if (session_pid > 0) {
      int st = 0;
      if (waitpid(session_pid, &st, WNOHANG) == session_pid) {
        session_status = std::string("session ended (") + (WIFEXITED(st) && WEXITSTATUS(st) == 0 ? "saved" : "failed") + ")";
        session_pid = -1;
      }
    }
    int fw = 0, fh = 0;
    window.framebuffer_size(fw, fh);
    glViewport(0, 0, fw, fh);
    glClearColor(0.1f, 0.1f, 0.11f, 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    // The stimulus behind the panels: the bake's mesh (or the default scene) with the chosen texture.
    if (workspace == 0) {
      std::error_code ec;
      const bool baked = std::filesystem::exists(out / "bake" / "mesh.glb", ec);
      const std::string key = std::to_string(baked) + std::to_string(preview);
      if (!stim || key != stim_key) {
        StimulusSpec spec;
        if (baked) spec.mesh = out / "bake" / "mesh.glb";
        if (baked && preview == 3) spec.texture = out / "bake" / "ao.png";
        else if (baked && preview > 0 && std::filesystem::exists(out / "textures" / ("texture" + std::to_string(preview) + ".png"), ec))
          spec.texture = out / "textures" / ("texture" + std::to_string(preview) + ".png");
        Result<LoadedStimulus> l = load_stimulus_files(spec);
        if (l) stim = std::move(l).value();
        stim_key = key;
      }
      if (stim) {
        stim->spec.material = material;
        stim->spec.lighting = presets[lighting];
        stim->spec.width = fw;
        stim->spec.height = fh;
        (void)renderer.draw(stim->scene(), {fw, fh}, 0.0f);
      }
    }

    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(float(fw), workspace == 0 ? 260.0f : float(fh)));
    ImGui::SetNextWindowBgAlpha(workspace == 0 ? 0.6f : 1.0f);
    ImGui::Begin("Lucent", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove);
    if (ImGui::BeginTabBar("workspaces")) {
      for (int i = 0; i < 5; ++i) {
        char label[64];
        std::snprintf(label, sizeof label, "%s (F%d)", kWorkspaces[i], i + 1);
        if (ImGui::BeginTabItem(label, nullptr, wanted == i ? ImGuiTabItemFlags_SetSelected : 0)) {
          workspace = i;
          ImGui::EndTabItem();
        }
      }
      ImGui::EndTabBar();
    }
    wanted = -1;
    // The job line, in every workspace.
    {
      std::lock_guard<std::mutex> lock(job.m);
      if (job.running) {
        ImGui::Text("%s: %s", job.phase.c_str(), "working");
        ImGui::SameLine();
        ImGui::ProgressBar(float(job.fraction), ImVec2(300, 0));
        ImGui::SameLine();
        if (ImGui::Button("Cancel (C)")) job.cancel = true;
      } else if (!job.result.empty()) {
        ImGui::TextWrapped("%s", job.result.c_str());
      }
    }
    ImGui::Separator();
    switch (workspace) {
      case 0:
        ImGui::TextUnformatted("The translucency shader on the current bake (M mode, L lighting, N texture: none/1/2/AO)");
        {
          int mode = material.mode == ward::Mode::Reversed ? 1 : 0;
          ImGui::RadioButton("opaque (Eq. 6)", &mode, 0);
          ImGui::SameLine();
          ImGui::RadioButton("reversed (Eq. 7)", &mode, 1);
          material.mode = mode ? ward::Mode::Reversed : ward::Mode::Opaque;
          const char* names[] = {"diffused", "top", "front", "back"};
          ImGui::Combo("lighting", &lighting, names, 4);
          const char* tex[] = {"none", "texture 1", "texture 2", "the AO texture"};
          ImGui::Combo("texture", &preview, tex, 4);
          ImGui::SliderFloat("rho_d", &material.rho_d, 0.0f, 1.0f);
          ImGui::SliderFloat("rho_s", &material.rho_s, 0.0f, 1.0f);
          ImGui::SliderFloat("alpha", &material.alpha, ward::kMinAlpha, 1.0f, "%.4f", ImGuiSliderFlags_Logarithmic);
        }
        break;
      case 1:
        ImGui::InputText("mesh (empty: the default scene)", mesh_path, sizeof mesh_path);
        ImGui::InputInt("resolution", &res);
        ImGui::InputInt("samples", &samples);
        res = std::clamp(res, 16, 16384);
        samples = std::clamp(samples, 1, 1 << 20);
        if (ImGui::Button("Bake (B)")) start_bake();
        ImGui::SameLine();
        ImGui::InputText("environment (.hdr, empty: procedural)", env_path, sizeof env_path);
        if (ImGui::Button("Textures: the 28 candidates, texture 1 and 2 (T)")) start_textures();
        ImGui::Columns(2, nullptr, false);
        ImGui::TextUnformatted("AO texture");
        ao_pic.show(out / "bake" / "ao.png", 380);
        ImGui::NextColumn();
        ImGui::TextUnformatted("Candidates (orange: texture 1, cyan: texture 2)");
        sheet_pic.show(out / "textures" / "contact_sheet.png", float(fw) * 0.55f);
        ImGui::Columns(1);
        {  // Overriding the choice: the picked candidate becomes textureK.png, and override.json records it.
          std::error_code ec;
          const std::filesystem::path scores = out / "textures" / "scores.csv";
          if (std::filesystem::exists(scores, ec) && std::filesystem::last_write_time(scores, ec) != scores_stamp) {
            scores_stamp = std::filesystem::last_write_time(scores, ec);
            candidates.clear();
            std::istringstream in(read_text(scores));
            std::string line;
            std::getline(in, line);
            while (std::getline(in, line)) candidates.push_back(line.substr(0, line.find(',')));
          }
          for (int k = 0; k < 2 && !candidates.empty(); ++k) {
            ImGui::PushID(k);
            std::vector<const char*> names;
            for (const std::string& c : candidates) names.push_back(c.c_str());
            ImGui::SetNextItemWidth(160);
            ImGui::Combo("", &override_pick[k], names.data(), int(names.size()));
            ImGui::SameLine();
            char label[64];
            std::snprintf(label, sizeof label, "use as texture %d (recorded)", k + 1);
            if (ImGui::Button(label) && override_pick[k] >= 0) {
              const std::string name = candidates[size_t(override_pick[k])];
              const std::filesystem::path dir = out / "textures";
              const std::string target = "texture" + std::to_string(k + 1) + ".png";
              Status st = write_atomically(dir / target, [&](const std::filesystem::path& tmp) -> Status {
                std::error_code e2;
                std::filesystem::copy_file(dir / "textures" / (name + ".png"), tmp, std::filesystem::copy_options::overwrite_existing, e2);
                return e2 ? Status(Error::runtime(target + ": " + e2.message())) : Status{};
              });
              nlohmann::json o = nlohmann::json::object();
              if (std::filesystem::exists(dir / "override.json", ec)) {
                nlohmann::json old = nlohmann::json::parse(read_text(dir / "override.json"), nullptr, false);
                if (!old.is_discarded()) o = old;
              }
              const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
              char when[32];
              std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
              std::string chosen = "?";
              nlohmann::json sel = nlohmann::json::parse(read_text(dir / "selection.json"), nullptr, false);
              const std::string key = "texture" + std::to_string(k + 1);
              if (!sel.is_discarded() && sel.contains(key)) chosen = sel[key].value("name", "?");
              o[key] = {{"candidate", name}, {"at", when}, {"chosen_by_the_metric", chosen}};
              if (st) st = write_text_file(dir / "override.json", o.dump(2) + "\n");
              std::lock_guard<std::mutex> lock(job.m);
              job.result = st ? target + " is now " + name + " (recorded in override.json)" : st.error().message;
            }
            ImGui::PopID();
          }
        }
        break;
      case 2:
        ImGui::InputFloat("longest side (mm)", &size_mm);
        size_mm = std::clamp(size_mm, 1.0f, 10000.0f);
        if (ImGui::Button("Pre-flight and export texture 1 and 2 (E)")) start_export();
        {
          std::lock_guard<std::mutex> lock(job.m);
          ImGui::TextUnformatted(preflight_text.empty() ? "(no export yet)" : preflight_text.c_str());
        }
        break;
      case 3:
        ImGui::InputText("protocol", protocol_path, sizeof protocol_path);
        ImGui::InputText("database", db_path, sizeof db_path);
        ImGui::InputText("participant", participant, sizeof participant);
        ImGui::Checkbox("participant's view full screen on the last monitor", &fullscreen);
        if (session_pid < 0 && ImGui::Button("Start the session (S)")) start_session();
        ImGui::TextWrapped("%s", session_status.c_str());
        ImGui::TextWrapped("The participant's window shows one thing at a time; keys 0-6 rate, Space pauses, Esc asks "
                           "before stopping, and every answer is stored before the next trial.");
        break;
      case 4:
        ImGui::InputText("database", db_path, sizeof db_path);
        if (ImGui::Button("Tables 1-4 (R)")) start_tables();
        {
          std::lock_guard<std::mutex> lock(job.m);
          ImGui::TextUnformatted(tables_text.empty() ? "(no tables yet)" : tables_text.c_str());
        }
        {
          std::error_code ec;
          std::filesystem::path plot;
          if (std::filesystem::is_directory(out / "tables", ec))
            for (const auto& e : std::filesystem::directory_iterator(out / "tables"))
              if (e.path().extension() == ".png" && e.path().filename().string().rfind("boxplot_", 0) == 0 &&
                  (plot.empty() || e.path() < plot))
                plot = e.path();
          if (!plot.empty()) plot_pic.show(plot, 600);
        }
        break;
      default: break;
    }
    ImGui::End();
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    if (screenshot) {  // what the window shows, before the swap
      std::vector<unsigned char> px(size_t(fw) * size_t(fh) * 3);
      glPixelStorei(GL_PACK_ALIGNMENT, 1);
      glReadPixels(0, 0, fw, fh, GL_RGB, GL_UNSIGNED_BYTE, px.data());
      Image img(fw, fh, 3);
      for (int y = 0; y < fh; ++y)
        for (int x = 0; x < fw; ++x)
          for (int c = 0; c < 3; ++c) img.at(x, fh - 1 - y, c) = float(px[(size_t(y) * size_t(fw) + size_t(x)) * 3 + size_t(c)]) / 255.0f;
      char name[96];
      std::snprintf(name, sizeof name, "app-%02d-%s.png", shot++, kWorkspaces[workspace]);
      std::string n(name);
      std::replace(n.begin(), n.end(), ' ', '_');
      std::replace(n.begin(), n.end(), '&', 'n');
      (void)ensure_directory(out / "screenshots");
      (void)write_image(out / "screenshots" / n, img);
    }
    window.swap_buffers();
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (frames > 5) {  // past the first frames, which compile shaders
      if (job.running) {
        worst_ms_busy = std::max(worst_ms_busy, ms);
        ++busy_frames;
      } else {
        worst_ms_idle = std::max(worst_ms_idle, ms);
      }
    }
    if (*max_frames > 0 && ++frames >= *max_frames) break;
    if (*max_frames == 0) ++frames;
  }
  job.cancel = true;
  if (job.thread.joinable()) job.thread.join();
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  nlohmann::json stats = {{"frames", frames}, {"frames_during_jobs", busy_frames}, {"worst_frame_ms_during_jobs", worst_ms_busy},
                          {"worst_frame_ms_idle", worst_ms_idle}};
  (void)write_text_file(out / "app-frames.json", stats.dump(2) + "\n");
  std::printf("lucent app: %ld frames, worst %.1f ms while a job ran (%ld frames), %.1f ms otherwise\n", frames,
              worst_ms_busy, busy_frames, worst_ms_idle);
  return kOk;
}

}  // namespace lucent::cli
