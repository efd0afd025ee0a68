// `lucent app` (and `lucent` with no arguments on a display): one window for the whole workflow.
// Each workspace is a thin shell over the library calls the commands make; long work runs on a
// worker thread with progress and cancel, and writes its outputs whole or not at all.
#include "render/gl.h"
#include "core/check.h"

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <future>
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
#include "app/material_panel.h"
#include "app/viewer_keys.h"
#include "app/scene_input.h"
#include "study/stimulus_set.h"
#include "app/textures_run.h"
#include "analysis/report.h"
#include "analysis/tables.h"
#include "bake/baker.h"
#include "core/atomic_file.h"
#include "core/default_scene.h"
#include "io/image_io.h"
#include "io/mesh_import.h"
#include "pathtrace/stimulus_reference.h"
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

// An image shown in a panel: read on a thread of its own when its file changes (a large PNG takes
// longer than a frame), uploaded when ready; the previous one stays on screen meanwhile.
struct Picture {
  std::filesystem::path file;
  std::filesystem::file_time_type stamp{};
  GLuint texture = 0;
  int w = 0, h = 0;
  std::future<Result<Image>> pending;
  void show(const std::filesystem::path& f, float max_w) {
    std::error_code ec;
    if (!std::filesystem::exists(f, ec)) {
      ImGui::TextDisabled("(%s not made yet)", f.filename().c_str());
      return;
    }
    const auto t = std::filesystem::last_write_time(f, ec);
    if ((f != file || t != stamp) && !pending.valid()) {
      pending = std::async(std::launch::async, [f, width = int(max_w)]() -> Result<Image> {
        Result<Image> img = read_image(f);
        if (!img) return img;
        return shrink_to_width(std::move(img).value(), width);
      });
      file = f;
      stamp = t;
    }
    if (pending.valid() && pending.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
      Result<Image> img = pending.get();
      if (img) {
        texture = upload_image(*img, texture);
        w = img->width;
        h = img->height;
      }
    }
    if (texture == 0) {
      ImGui::TextDisabled("(loading %s)", f.filename().c_str());
      return;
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

// The Stimulus workspace's keys, as shown on screen (those of `lucent view`, in one window).
const char* kStimulusKeys =
    "Q/A rho_d up/down   W/S rho_s up/down   E/D alpha up/down (x1.25)   M mode   L lighting   N texture   "
    "arrows or mouse drag: orbit   G path-traced reference (C cancels)";

// A print package's mesh is Z up in millimetres; shown Y up (a quarter turn about x), like the bake.
glm::vec3 z_up_to_y_up(const glm::vec3& p) { return {p.x, p.z, -p.y}; }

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
  char set_path[1024] = {0};
  std::snprintf(set_path, sizeof set_path, "%s", args.value_or("set", "stimuli/default.toml").c_str());
  std::filesystem::path set_dir;  // the last set built here
  // `lucent bench app`: bake from frame 40, quit when the bake has ended, report the frame times.
  const bool bench = args.flag("bench");
  std::vector<double> busy_ms, idle_ms;  // frame times while a job ran and otherwise
  bool bench_started = false;
  int res = int(*bake_res), samples = int(*bake_samples);
  float denoise = bake::BakeOptions{}.denoise;  // the bake's denoiser, sigma in texels
  Result<double> export_mm = args.number("export-mm", 100, 1, 10000);
  if (!export_mm) return report(export_mm.error());
  float size_mm = float(*export_mm);
  Job job;
  Picture ao_pic, sheet_pic, plot_pic, overview_pic;
  std::string preflight_text, tables_text, session_status;
  std::filesystem::path tables_plot;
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
  auto preset_at = [](int i) { return lighting_presets()[size_t(i)].preset; };
  float azimuth = 20, elevation = 15, exposure = 0;
  glm::vec3 light_direction{0.3f, 1.0f, 0.4f};
  // The Export workspace's model: texture 1's package, with the pre-flight's problem places.
  std::optional<print::PreflightReport> export_report;
  std::filesystem::path export_glb;
  std::optional<LoadedStimulus> export_stim;
  std::filesystem::path export_stim_key;
  float export_az = 20, export_el = 25;
  bool confirm_close = false, close_confirmed = false;
  long frames = 0;
  pid_t session_pid = -1;
  const std::filesystem::path status_path = out / "session-status.json";
  nlohmann::json session_view;  // the session's last status
  std::filesystem::file_time_type status_stamp{};
  int shot = 0;

  // The Stimulus workspace's path-traced reference of what the shader shows: rendered in passes
  // on the job thread, each finished pass published here for the window to show beside it.
  struct ReferenceView {
    std::mutex m;
    Image display;  // RGB, display-encoded
    int version = 0, spp = 0;
    double noise = 0;
    std::string label;
  } refview;
  GLuint ref_texture = 0;
  int ref_shown = -1, ref_w = 0, ref_h = 0;
  int medium_pick = 0;
  auto start_reference = [&] {
    if (!stim || job.running) return;
    LoadedStimulus copy = *stim;
    copy.spec.width = 320;
    copy.spec.height = std::max(16, int(320.0f * float(stim->spec.height) / float(std::max(1, stim->spec.width))));
    copy.spec.medium = LUCENT_VALUE(medium_preset(medium_presets()[size_t(medium_pick)].name));
    const float ev = exposure;
    job.start("reference", [&, copy, ev]() -> Status {
      Result<pathtrace::StimulusReference> ref = pathtrace::make_stimulus_reference(copy);
      if (!ref) return ref.error();
      Result<std::unique_ptr<pathtrace::PathTracer>> pt =
          pathtrace::PathTracer::build(ref->scene, ref->options, copy.spec.mesh ? copy.spec.mesh->string() : "the default scene");
      if (!pt) return pt.error();
      pathtrace::Accumulator acc(copy.spec.width, copy.spec.height);
      const int total = 1024;
      for (int done = 0, pass = 1; done < total; done += pass, pass = std::min(pass * 2, 64)) {
        pathtrace::Control ctl;
        ctl.cancel = &job.cancel;
        ctl.progress = [&](double f) { job.progress("reference", (done + f * pass) / total); };
        if (Status st = (*pt)->render(acc, done, pass, ctl); !st)
          return Error::runtime("stopped at " + std::to_string(acc.samples) + " spp");
        Image rgb = display_rgb(acc.image(), ev);
        std::lock_guard<std::mutex> lock(refview.m);
        refview.display = std::move(rgb);
        refview.spp = acc.samples;
        refview.noise = acc.noise();
        refview.label = copy.spec.medium->preset + ", " + preset_name(copy.spec.lighting);
        ++refview.version;
      }
      return {};
    });
  };

  auto start_bake = [&] {
    job.start("bake", [&, mesh = std::string(mesh_path), res, samples, denoise]() -> Status {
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
      bo.denoise = denoise;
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
      Result<std::unique_ptr<raytrace::RayScene>> scene = raytrace::RayScene::build(in->mesh);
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
      std::optional<print::PreflightReport> report1;
      std::filesystem::path glb1;
      for (const char* t : {"texture1.png", "texture2.png"}) {
        Result<print::ExportInput> in = print::load_export_input(out / "bake", out / "textures" / t);
        if (!in) return in.error();
        Result<print::ExportResult> r = print::export_package(*in, eo, out / "export");
        if (!r) return r.error();
        text += print::format_preflight_text(r->preflight, r->folder.filename().string()) + "\n";
        if (!report1) {
          report1 = r->preflight;
          for (const std::string& f : r->files)
            if (std::filesystem::path(f).extension() == ".glb") glb1 = r->folder / f;
        }
      }
      std::lock_guard<std::mutex> lock(job.m);
      preflight_text = text;
      export_report = report1;
      export_glb = glb1;
      return {};
    });
  };
  auto start_set = [&] {
    job.start("stimulus set", [&, file = std::string(set_path)]() -> Status {
      // The calls `lucent stimuli build` makes, with the job's progress and cancel.
      Result<study::SetSpec> set = study::load_set(file, std::nullopt);
      if (!set) return set.error();
      const std::filesystem::path dir = out / "sets" / set->name;
      study::BuildControl control;
      control.progress = [&](const std::string& what, double f) { job.progress(what.c_str(), f); };
      control.cancel = &job.cancel;
      control.log = [](const std::string& line) {  // the app's log
        std::printf("%s\n", line.c_str());
        std::fflush(stdout);
      };
      const study::BuildSummary sum = study::build_set(*set, dir, control);
      {
        std::lock_guard<std::mutex> lock(job.m);
        set_dir = dir;
      }
      if (!sum.failures.empty()) return Error::runtime(std::to_string(sum.failures.size()) + " stage(s) failed, first: " + sum.failures.front());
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
      std::filesystem::path plot;  // the first box plot, to show
      for (const std::filesystem::path& f : *files)
        if (f.extension() == ".png" && f.filename().string().rfind("boxplot_", 0) == 0 && (plot.empty() || f < plot)) plot = f;
      std::lock_guard<std::mutex> lock(job.m);
      tables_text = analysis::tables_markdown(*a);
      tables_plot = plot;
      return {};
    });
  };
  auto start_session = [&] {
    std::error_code ec;
    const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (ec) return;
    std::error_code rm;
    std::filesystem::remove(status_path, rm);
    // The participant's window is its own process; this window is the experimenter's view of it
    // (the status file, pause and stop). Full screen, the participant's window shows nothing else.
    std::vector<std::string> argv_s = {self.string(), "session", protocol_path, "--participant", participant,
                                       "--db", db_path, "--status", status_path.string()};
    if (fullscreen) {
      argv_s.push_back("--fullscreen");
      argv_s.push_back("--participant-only");
    }
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
      execv(argv[0], argv.data());
      _exit(127);
    }
    session_pid = pid;
    session_status = std::string("session of ") + participant + " running in its own window (the participant's view)";
  };

  for (;;) {
    // Closing during a session or a job asks first (the session's answers are stored as given).
    if (close_confirmed) break;
    if (window.should_close()) {
      if (session_pid < 0 && !job.running) break;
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
      ward::Material& m = material;
      if (key >= GLFW_KEY_F1 && key <= GLFW_KEY_F5) workspace = wanted = key - GLFW_KEY_F1;  // the keys after it see it
      else if (key == GLFW_KEY_B && workspace == 1) start_bake();
      else if (key == GLFW_KEY_T && workspace == 1) start_textures();
      else if (key == GLFW_KEY_C) job.cancel = true;
      else if (key == GLFW_KEY_E && workspace == 2) start_export();
      else if (key == GLFW_KEY_S && workspace == 3 && session_pid < 0) start_session();
      else if (key == GLFW_KEY_SPACE && workspace == 3 && session_pid > 0) kill(session_pid, SIGUSR1);
      else if (key == GLFW_KEY_X && workspace == 3 && session_pid > 0) kill(session_pid, SIGTERM);
      else if (key == GLFW_KEY_R && workspace == 4) start_tables();
      else if (key == GLFW_KEY_U && workspace == 1) start_set();
      else if (workspace == 0 && apply_viewer_key(key, m, azimuth, elevation)) {}
      else if (key == GLFW_KEY_L && workspace == 0) lighting = (lighting + 1) % int(lighting_presets().size());
      else if (key == GLFW_KEY_G && workspace == 0) start_reference();
      else if (workspace == 2 && (key == GLFW_KEY_LEFT || key == GLFW_KEY_RIGHT || key == GLFW_KEY_UP || key == GLFW_KEY_DOWN)) {
        ward::Material unused;  // only the orbit keys here
        apply_viewer_key(key, unused, export_az, export_el);
      }
      else if (key == GLFW_KEY_N && workspace == 0) preview = (preview + 1) % 4;
      else if (key == GLFW_KEY_P) screenshot = true;
      else if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(window.handle(), GLFW_TRUE);
    }
    if (!io.WantCaptureMouse && ImGui::IsMouseDragging(ImGuiMouseButton_Left) && (workspace == 0 || workspace == 2)) {
      (workspace == 0 ? azimuth : export_az) += io.MouseDelta.x * 0.4f;
      float& e = workspace == 0 ? elevation : export_el;
      e = std::clamp(e + io.MouseDelta.y * 0.4f, -85.0f, 85.0f);
    }
    // The benchmark opens Bake & textures (the tab shows from the next frame), measures its frames
    // without a job, and bakes from frame 40, as a person would.
    if (bench && frames == 0) workspace = wanted = 1;
    if (bench && !bench_started && frames >= 40) {
      start_bake();
      bench_started = true;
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
        stim->spec.lighting = preset_at(lighting);
        stim->spec.light_direction = light_direction;
        stim->spec.azimuth_deg = azimuth;
        stim->spec.elevation_deg = elevation;
        const int vh = std::max(1, fh - 300);  // below the panel
        stim->spec.width = fw;
        stim->spec.height = vh;
        glViewport(0, 0, fw, vh);
        (void)renderer.draw(stim->scene(), {fw, vh}, exposure);
        glViewport(0, 0, fw, fh);
      }
    }

    // The Export workspace's model: texture 1's package below the panel, the pre-flight's problem
    // places marked on it (red: holes' edges, magenta: non-manifold edges, yellow: thin walls).
    const float export_panel_h = 300.0f;
    std::vector<std::pair<ImVec2, ImU32>> marks;
    if (workspace == 2) {
      std::filesystem::path glb;
      std::optional<print::PreflightReport> rep_copy;
      {
        std::lock_guard<std::mutex> lock(job.m);
        glb = export_glb;
        rep_copy = export_report;
      }
      std::error_code ec;
      if (!glb.empty() && std::filesystem::exists(glb, ec) && glb != export_stim_key) {
        StimulusSpec spec;
        spec.mesh = glb;
        spec.flip_inward = false;
        if (std::filesystem::exists(out / "textures" / "texture1.png", ec)) spec.texture = out / "textures" / "texture1.png";
        Result<LoadedStimulus> l = load_stimulus_files(spec);
        if (l) {
          Mesh turned = *l->mesh;
          for (glm::vec3& p : turned.positions) p = z_up_to_y_up(p);
          for (glm::vec3& n : turned.normals) n = z_up_to_y_up(n);
          l->mesh = std::make_shared<const Mesh>(std::move(turned));
          export_stim = std::move(l).value();
          if (rep_copy)
            std::printf("lucent app: export view: texture 1's package, %zu problem places marked (%zu at holes' edges, "
                        "%zu non-manifold, %zu thin walls)\n",
                        rep_copy->boundary_places.size() + rep_copy->nonmanifold_places.size() + rep_copy->thin_places.size(),
                        rep_copy->boundary_places.size(), rep_copy->nonmanifold_places.size(), rep_copy->thin_places.size());
          std::fflush(stdout);
        }
        export_stim_key = glb;
      }
      const int vh = std::max(1, fh - int(export_panel_h));
      if (export_stim && rep_copy) {
        export_stim->spec.material = ward::Material{};
        export_stim->spec.lighting = LightingPreset::Diffused;
        export_stim->spec.azimuth_deg = export_az;
        export_stim->spec.elevation_deg = export_el;
        export_stim->spec.width = fw;
        export_stim->spec.height = vh;
        const StimulusScene sc = export_stim->scene();
        glViewport(0, 0, fw, vh);  // the bottom of the window: GL counts rows from there
        (void)renderer.draw(sc, {fw, vh}, 0.0f);
        glViewport(0, 0, fw, fh);
        auto mark = [&](const std::vector<print::Place>& places, ImU32 colour) {
          for (const print::Place& pl : places)
            if (std::optional<glm::vec2> px = sc.camera.to_pixels(z_up_to_y_up(pl.point_mm), fw, vh))
              marks.push_back({ImVec2(px->x, export_panel_h + px->y), colour});
        };
        mark(rep_copy->boundary_places, IM_COL32(255, 60, 60, 255));
        mark(rep_copy->nonmanifold_places, IM_COL32(255, 60, 255, 255));
        mark(rep_copy->thin_places, IM_COL32(255, 220, 0, 255));
      }
    }

    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(float(fw), workspace == 0 ? 300.0f : workspace == 2 ? export_panel_h : float(fh)));
    ImGui::SetNextWindowBgAlpha(1.0f);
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
        ImGui::TextUnformatted("The translucency shader on the current bake (or the default scene)");
        ImGui::TextUnformatted(kStimulusKeys);
        {
          mode_and_lighting_controls(material, lighting, 200);
          ImGui::SameLine();
          const char* tex[] = {"none", "texture 1", "texture 2", "the AO texture"};
          ImGui::SetNextItemWidth(200);
          ImGui::Combo("texture", &preview, tex, 4);
          ImGui::Columns(3, nullptr, false);
          ward_sliders(material);
          ImGui::NextColumn();
          light_sliders(material);
          ImGui::NextColumn();
          ImGui::SliderFloat("azimuth", &azimuth, -180.0f, 180.0f);
          ImGui::SliderFloat("elevation", &elevation, -85.0f, 85.0f);
          ImGui::SliderFloat("exposure (EV)", &exposure, -6.0f, 6.0f);
          if (preset_at(lighting) == LightingPreset::Directional) ImGui::SliderFloat3("light direction", &light_direction.x, -1.0f, 1.0f);
          ImGui::Columns(1);
          std::vector<const char*> media;
          for (const MediumPreset& mp : medium_presets()) media.push_back(mp.name);
          ImGui::SetNextItemWidth(200);
          ImGui::Combo("medium", &medium_pick, media.data(), int(media.size()));
          ImGui::SameLine();
          if (ImGui::Button("Path-traced reference (G)")) start_reference();
        }
        break;
      case 1:
        ImGui::InputText("mesh (empty: the default scene)", mesh_path, sizeof mesh_path);
        ImGui::InputInt("resolution", &res);
        ImGui::InputInt("samples", &samples);
        res = std::clamp(res, 16, 16384);
        samples = std::clamp(samples, 1, 1 << 20);
        ImGui::SliderFloat("denoise (sigma, texels; 0: off)", &denoise, 0.0f, 2.0f, "%.2f");
        if (ImGui::Button("Bake (B)")) start_bake();
        ImGui::SameLine();
        ImGui::InputText("environment (.hdr, empty: procedural)", env_path, sizeof env_path);
        if (ImGui::Button("Textures: the 28 candidates, texture 1 and 2 (T)")) start_textures();
        ImGui::InputText("stimulus set (.toml)", set_path, sizeof set_path);
        ImGui::SameLine();
        if (ImGui::Button("Build the set (U)")) start_set();
        {
          std::filesystem::path sd;
          {
            std::lock_guard<std::mutex> lock(job.m);
            sd = set_dir;
          }
          if (!sd.empty()) {
            ImGui::Text("stimulus set in %s (manifest.json, index.html):", sd.c_str());
            overview_pic.show(sd / "overview.png", float(fw) - 20);
          }
        }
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
        ImGui::TextUnformatted("Below: texture 1's package (arrows or mouse drag orbit); marked: red holes' edges, magenta "
                               "non-manifold edges, yellow thin walls");
        ImGui::BeginChild("preflight", ImVec2(0, 0), true);
        {
          std::lock_guard<std::mutex> lock(job.m);
          ImGui::TextUnformatted(preflight_text.empty() ? "(no export yet)" : preflight_text.c_str());
        }
        ImGui::EndChild();
        break;
      case 3:
        ImGui::InputText("protocol", protocol_path, sizeof protocol_path);
        ImGui::InputText("database", db_path, sizeof db_path);
        ImGui::InputText("participant", participant, sizeof participant);
        ImGui::Checkbox("participant's view full screen on the last monitor", &fullscreen);
        if (session_pid < 0 && ImGui::Button("Start the session (S)")) start_session();
        ImGui::TextWrapped("%s", session_status.c_str());
        {  // The experimenter's view of the running session, from its status file.
          std::error_code ec;
          if (std::filesystem::exists(status_path, ec) && std::filesystem::last_write_time(status_path, ec) != status_stamp) {
            status_stamp = std::filesystem::last_write_time(status_path, ec);
            nlohmann::json j = nlohmann::json::parse(read_text(status_path), nullptr, false);
            if (!j.is_discarded()) session_view = j;
          }
          if (session_view.is_object()) {
            const int answered = session_view.value("answered", 0), total = session_view.value("total", 0);
            ImGui::Text("participant %s | %d / %d answered | %s", session_view.value("participant", std::string()).c_str(),
                        answered, total, session_view.value("stage", std::string()).c_str());
            ImGui::ProgressBar(total > 0 ? float(answered) / float(total) : 0.0f, ImVec2(400, 0));
            const std::string todo = session_view.value("experimenter", std::string());
            if (!todo.empty()) ImGui::TextWrapped("%s", todo.c_str());
            const std::string next = session_view.value("next", std::string());
            if (!next.empty()) ImGui::TextWrapped("Next sample to place: %s", next.c_str());
          }
          if (session_pid > 0) {
            if (ImGui::Button("Pause / resume (Space)")) kill(session_pid, SIGUSR1);
            ImGui::SameLine();
            if (ImGui::Button("Stop the session (X); every answer given is kept")) kill(session_pid, SIGTERM);
          }
        }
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
          std::filesystem::path plot;
          {
            std::lock_guard<std::mutex> lock(job.m);
            plot = tables_plot;
          }
          if (!plot.empty()) plot_pic.show(plot, 600);
        }
        break;
      default: break;
    }
    ImGui::End();
    // The reference beside the real-time view, bottom right of the Stimulus workspace.
    if (workspace == 0) {
      {
        std::lock_guard<std::mutex> lock(refview.m);
        if (refview.version != ref_shown && !refview.display.empty()) {
          ref_texture = upload_image(refview.display, ref_texture);
          ref_w = refview.display.width;
          ref_h = refview.display.height;
          ref_shown = refview.version;
        }
      }
      if (ref_texture) {
        ImGui::SetNextWindowPos(ImVec2(float(fw) - 10.0f, float(fh) - 10.0f), ImGuiCond_Always, ImVec2(1.0f, 1.0f));
        ImGui::Begin("Path-traced reference", nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse);
        {
          std::lock_guard<std::mutex> lock(refview.m);
          ImGui::Text("%s: %d spp, noise %.4f", refview.label.c_str(), refview.spp, refview.noise);
        }
        ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(ref_texture)), ImVec2(float(ref_w), float(ref_h)));
        ImGui::End();
      }
    }
    for (const auto& [at, colour] : marks) {
      ImGui::GetForegroundDrawList()->AddCircle(at, 9.0f, colour, 16, 2.5f);
      ImGui::GetForegroundDrawList()->AddCircleFilled(at, 3.0f, colour);
    }
    if (confirm_close) {
      ImGui::SetNextWindowPos(ImVec2(float(fw) * 0.5f, float(fh) * 0.5f), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
      ImGui::Begin("Close Lucent?", nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoCollapse);
      if (session_pid > 0)
        ImGui::TextUnformatted("A session is running in the participant's window. Every answer given is already stored,\n"
                               "and the session goes on in its own window; it resumes where it stopped if closed later.");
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
      nlohmann::json j = {{"during_bake", js(b)}, {"otherwise", js(i)}, {"bake_resolution", res}, {"bake_samples", samples},
                          {"mesh", std::string(mesh_path).empty() ? "default scene" : std::string(mesh_path)}};
      if (Status st = write_text_file(*json, j.dump(2) + "\n"); !st) return report(st.error());
    }
  }
  return kOk;
}

}  // namespace lucent::cli
