// `lucent app` (and `lucent` with no arguments on a display): one window for the whole workflow.
// Each workspace (app/workspaces/) is a thin shell over the library calls the commands make; long
// work runs on a worker thread with progress and cancel, and writes its outputs whole or not at
// all. This file is the window's loop: the tabs, the job line, the global keys, closing, and
// screenshots.
#include "render/gl.h"

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/gl_image.h"
#include "app/key_queue.h"
#include "app/workspaces/workspace.h"
#include "core/atomic_file.h"
#include "io/image_io.h"
#include "render/gl_context.h"

namespace lucent::cli {

namespace {

using Clock = std::chrono::steady_clock;

// Percentiles and the largest of frame times (ms), for app-frames.json and the benchmark line.
struct FrameStats {
  double p50 = 0, p95 = 0, p99 = 0, max = 0;
  size_t n = 0;
};
FrameStats frame_stats(std::vector<double> ms) {
  FrameStats f;
  f.n = ms.size();
  if (ms.empty()) return f;
  std::sort(ms.begin(), ms.end());
  auto at = [&](double q) { return ms[std::min(ms.size() - 1, size_t(q * double(ms.size())))]; };
  f.p50 = at(0.5);
  f.p95 = at(0.95);
  f.p99 = at(0.99);
  f.max = ms.back();
  return f;
}

// What the window shows, read before the swap, as a PNG in OUT/screenshots.
void save_screenshot(const std::filesystem::path& out, int fw, int fh, int shot, const char* workspace) {
  const Image img = read_framebuffer(fw, fh);
  char name[96];
  std::snprintf(name, sizeof name, "app-%02d-%s.png", shot, workspace);
  std::string n(name);
  std::replace(n.begin(), n.end(), ' ', '_');
  std::replace(n.begin(), n.end(), '&', 'n');
  (void)ensure_directory(out / "screenshots");
  (void)write_image(out / "screenshots" / n, img);
}

}  // namespace

int run_app(const Args& args) {
  const std::filesystem::path out = args.text("out");
  Result<long> bake_res = args.integer("bake-res", 16, 16384), bake_samples = args.integer("bake-samples", 1, 1 << 20),
               max_frames = args.integer("frames", 0, 100000000);
  for (auto* r : {&bake_res, &bake_samples, &max_frames})
    if (!*r) return report(r->error());
  Result<double> export_mm = args.number("export-mm", 1, 10000);
  if (!export_mm) return report(export_mm.error());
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

  app::Shared shared;
  shared.out = out;
  std::snprintf(shared.db_path, sizeof shared.db_path, "%s", args.value_or("db", (out / "sessions.db").string()).c_str());
  std::vector<std::unique_ptr<app::Workspace>> workspaces;
  workspaces.push_back(app::make_stimulus_workspace(shared));
  workspaces.push_back(app::make_bake_workspace(shared, args, int(*bake_res), int(*bake_samples)));
  workspaces.push_back(app::make_export_workspace(shared, float(*export_mm)));
  workspaces.push_back(app::make_sessions_workspace(shared, args));
  workspaces.push_back(app::make_results_workspace(shared));
  const int kBakeWorkspace = 1;
  app::Job& job = shared.job;

  int workspace = 0, wanted = -1;
  // `lucent bench app`: bake from frame 40, quit when the bake has ended, report the frame times.
  const bool bench = args.flag("bench");
  std::vector<double> busy_ms, idle_ms;  // frame times while a job ran and otherwise
  bool bench_started = false;
  bool confirm_close = false, close_confirmed = false;
  long frames = 0;
  int shot = 0;
  auto closing_notes = [&] {
    std::string notes;
    for (const auto& w : workspaces)
      if (std::string n = w->closing_note(); !n.empty()) notes += n + "\n";
    return notes;
  };

  for (;;) {
    // Closing during a session or a job asks first (the session's answers are stored as given).
    if (close_confirmed) break;
    if (window.should_close()) {
      if (closing_notes().empty() && !job.running) break;
      glfwSetWindowShouldClose(window.handle(), GLFW_FALSE);
      confirm_close = true;
    }
    const auto t0 = Clock::now();
    window.poll_events();
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    const ImGuiIO& io = ImGui::GetIO();
    bool screenshot = false;
    for (int key : take_keys()) {
      if (confirm_close) {  // Y closes (a job is cancelled and leaves its previous output), N stays
        if (key == GLFW_KEY_Y) close_confirmed = true;
        else if (key == GLFW_KEY_N || key == GLFW_KEY_ESCAPE) confirm_close = false;
        continue;
      }
      if (io.WantTextInput) break;
      if (key >= GLFW_KEY_F1 && key < GLFW_KEY_F1 + int(workspaces.size())) workspace = wanted = key - GLFW_KEY_F1;  // the keys after it see it
      else if (key == GLFW_KEY_C) job.cancel = true;
      else if (workspaces[size_t(workspace)]->key(key)) {}
      else if (key == GLFW_KEY_P) screenshot = true;
      else if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(window.handle(), GLFW_TRUE);
    }
    app::Workspace& ws = *workspaces[size_t(workspace)];
    if (!io.WantCaptureMouse && ImGui::IsMouseDragging(ImGuiMouseButton_Left)) ws.drag(io.MouseDelta.x, io.MouseDelta.y);
    // The benchmark opens Bake & textures (the tab shows from the next frame), measures its frames
    // without a job, and presses B at frame 40, as a person would.
    if (bench && frames == 0) workspace = wanted = kBakeWorkspace;
    if (bench && !bench_started && frames >= 40) {
      workspaces[kBakeWorkspace]->key(GLFW_KEY_B);
      bench_started = true;
    }
    for (const auto& w : workspaces) w->tick();
    int fw = 0, fh = 0;
    window.framebuffer_size(fw, fh);
    const app::Frame frame{fw, fh};
    glViewport(0, 0, fw, fh);
    glClearColor(0.1f, 0.1f, 0.11f, 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    app::Workspace& shown = *workspaces[size_t(workspace)];
    shown.draw_view(frame);

    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(float(fw), shown.panel_height(frame)));
    ImGui::SetNextWindowBgAlpha(1.0f);
    ImGui::Begin("Lucent", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove);
    if (ImGui::BeginTabBar("workspaces")) {
      for (size_t i = 0; i < workspaces.size(); ++i) {
        char label[64];
        std::snprintf(label, sizeof label, "%s (F%zu)", workspaces[i]->name(), i + 1);
        if (ImGui::BeginTabItem(label, nullptr, wanted == int(i) ? ImGuiTabItemFlags_SetSelected : 0)) {
          workspace = int(i);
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
    // The tab bar may have switched workspaces this frame; the panel is the one now selected.
    workspaces[size_t(workspace)]->draw_panel(frame);
    ImGui::End();
    shown.draw_overlay(frame);
    if (confirm_close) {
      ImGui::SetNextWindowPos(ImVec2(float(fw) * 0.5f, float(fh) * 0.5f), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
      ImGui::Begin("Close Lucent?", nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse);
      const std::string notes = closing_notes();
      if (!notes.empty()) ImGui::TextUnformatted(notes.c_str());
      if (job.running)
        ImGui::TextUnformatted("A job is running: closing cancels it, and its folder keeps its previous output (or none).");
      ImGui::TextUnformatted("Close Lucent?  Y: close   N or Esc: stay");
      if (ImGui::Button("Close (Y)")) close_confirmed = true;
      ImGui::SameLine();
      if (ImGui::Button("Stay (N)")) confirm_close = false;
      ImGui::End();
    }
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    if (screenshot) save_screenshot(out, fw, fh, shot++, workspaces[size_t(workspace)]->name());
    window.swap_buffers();
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (frames > 5) (job.running ? busy_ms : idle_ms).push_back(ms);  // past the frames that compile shaders
    ++frames;
    if (bench && bench_started && !job.running) break;
    if (*max_frames > 0 && frames >= *max_frames) break;
  }
  job.cancel = true;
  if (job.thread.joinable()) job.thread.join();
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  const FrameStats b = frame_stats(busy_ms), i = frame_stats(idle_ms);
  nlohmann::json stats = {{"frames", frames}, {"frames_during_jobs", b.n}, {"worst_frame_ms_during_jobs", b.max},
                          {"worst_frame_ms_idle", i.max}};
  (void)write_text_file(out / "app-frames.json", stats.dump(2) + "\n");
  std::printf("lucent app: %ld frames, worst %.1f ms while a job ran (%zu frames), %.1f ms otherwise\n", frames, b.max,
              b.n, i.max);
  if (bench) {
    std::printf("lucent bench app: frame ms during the bake (%zu frames): median %.1f, p95 %.1f, p99 %.1f, worst %.1f\n"
                "                  frame ms otherwise (%zu frames):   median %.1f, p95 %.1f, p99 %.1f, worst %.1f\n"
                "                  median during / otherwise: %.2f; budget 33 ms %s\n",
                b.n, b.p50, b.p95, b.p99, b.max, i.n, i.p50, i.p95, i.p99, i.max, i.p50 > 0 ? b.p50 / i.p50 : 0.0,
                b.max < 33.0 ? "kept in every frame" : (b.p99 < 33.0 ? "kept in 99 % of the frames" : "missed"));
    std::printf("%s\n", job.result.c_str());
    if (auto json = args.value("json")) {
      auto js = [](const FrameStats& f) {
        return nlohmann::json{{"frames", f.n}, {"median_ms", f.p50}, {"p95_ms", f.p95}, {"p99_ms", f.p99}, {"worst_ms", f.max}};
      };
      nlohmann::json j = {{"during_bake", js(b)}, {"otherwise", js(i)}, {"bake_resolution", *bake_res}, {"bake_samples", *bake_samples},
                          {"mesh", args.value_or("mesh", "default scene")}};
      if (Status st = write_text_file(*json, j.dump(2) + "\n"); !st) return report(st.error());
    }
  }
  return kOk;
}

}  // namespace lucent::cli
