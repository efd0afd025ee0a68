#include "app/session_window.h"
#include "core/platform.h"

#include "render/gl.h"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <tuple>

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>
#include <nlohmann/json.hpp>

#include "app/gl_image.h"
#include "app/key_queue.h"
#include "app/scene_input.h"
#include "core/atomic_file.h"
#include "core/colour.h"
#include "experiment/session.h"
#include "io/image_io.h"
#include "render/gl_context.h"

namespace lucent::cli {

using namespace lucent::experiment;

Result<std::unique_ptr<SessionFiles>> open_session_files(const Args& args, const Protocol& p, const SessionRecord& rec,
                                                         const std::string& db) {
  std::filesystem::path dir;
  if (auto d = args.value("data-dir")) {
    dir = *d;
  } else {
    const std::filesystem::path dbp(db);
    dir = dbp.parent_path() / (dbp.stem().string() + "-sessions");
  }
  return SessionFiles::open(p, rec, dir);
}

namespace {

void wrapped(const std::string& text) { ImGui::TextWrapped("%s", text.c_str()); }

// The experimenter's remote controls when the app runs the session (--status): SIGUSR1 pauses or
// resumes, SIGTERM stops the session the way Esc + Y does (every answer given is kept).
std::atomic<int> g_pause_requests{0};
std::atomic<bool> g_stop_request{false};
extern "C" void on_pause_signal(int) { g_pause_requests.fetch_add(1); }
extern "C" void on_stop_signal(int) { g_stop_request.store(true); }

std::string sample_of(const Condition& c) { return c.geometry + "_" + c.texture; }

// What the experimenter's view shows, as JSON (written whole, replaced when it changes).
std::string session_status_json(const SessionRunner& runner, const Screen& sc, const std::string& participant) {
  nlohmann::json j = {{"participant", participant}, {"answered", runner.answered()}, {"total", runner.total()},
                      {"stage", stage_name(sc.stage)}, {"experimenter", sc.experimenter_text}};
  if (const Trial* next = runner.upcoming())
    j["next"] = next->condition.geometry.empty() ? next->condition.describe()
                                                 : sample_of(next->condition) + " under " + next->condition.lighting + " lighting";
  return j.dump(2) + "\n";
}

// Screen areas in window pixels (top-left origin): the stimulus region, the participant's panel
// below it, the experimenter's strip beside the panel. Off the trial screens the participant's
// panel takes the stimulus region too.
struct Box {
  float x = 0, y = 0, w = 0, h = 0;
};
struct Layout {
  Box stimulus, panel, strip;
};
Layout layout(int fw, int fh, bool trial, bool strip) {
  Layout l;
  const float split = std::round(float(fh) * 0.72f);
  const float panel_w = strip ? std::round(float(fw) * 0.62f) : float(fw);
  l.stimulus = {0, 0, float(fw), split};
  l.panel = trial ? Box{0, split, panel_w, float(fh) - split} : Box{0, 0, panel_w, float(fh)};
  l.strip = {panel_w, trial ? split : 0.0f, float(fw) - panel_w, trial ? float(fh) - split : float(fh)};
  return l;
}

// The drive value (0..1) that gives linear luminance `lin` (0..1 of the screen's range): the
// inverse of the display profile's gamma, or of its measured, rising LUT.
float drive_of(float lin, const DisplayProfile& d) {
  lin = std::clamp(lin, 0.0f, 1.0f);
  if (d.lut.size() >= 2) {
    const std::vector<double>& lut = d.lut;
    const double target = lut.front() + double(lin) * (lut.back() - lut.front());
    size_t k = 1;
    while (k + 1 < lut.size() && lut[k] < target) ++k;
    const double t = std::clamp((target - lut[k - 1]) / (lut[k] - lut[k - 1]), 0.0, 1.0);
    return float((double(k - 1) + t) / double(lut.size() - 1));
  }
  return std::pow(lin, float(1.0 / d.gamma));
}

// An image's drive values for the display profile: the sRGB-encoded picture decoded to linear
// light, then through the screen's inverse response.
Image for_display(Image img, const DisplayProfile& d) {
  if (!d.set) return img;
  for (size_t i = 0; i < img.pixels.size(); ++i) {
    if (img.channels == 4 && i % 4 == 3) continue;
    img.pixels[i] = drive_of(srgb_decode(std::clamp(img.pixels[i], 0.0f, 1.0f)), d);
  }
  return img;
}

struct Texture {
  GLuint id = 0;
  int w = 0, h = 0;
};

// The stimulus's box inside a region: the profile's visual angle, 1:1 pixels (a profile without
// an angle), or fitted (no profile); centred. `note` says when the region is too small.
Box place(const Box& region, int natural_w, int natural_h, const DisplayProfile& d, int screen_px, std::string& note) {
  float w = float(natural_w), h = float(natural_h);
  if (d.set && d.stimulus_deg > 0) {
    const float want = float(d.pixels_for_degrees(d.stimulus_deg, screen_px));
    h = h * want / std::max(1.0f, w);
    w = want;
  } else if (!d.set) {
    const float s = std::min(region.w / std::max(1.0f, w), region.h / std::max(1.0f, h));
    w *= s;
    h *= s;
  }
  if (w > region.w + 0.5f || h > region.h + 0.5f) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "the stimulus needs %.0f x %.0f px, the region has %.0f x %.0f: shown smaller", w, h,
                  region.w, region.h);
    note = buf;
    const float s = std::min(region.w / w, region.h / h);
    w *= s;
    h *= s;
  }
  return {region.x + 0.5f * (region.w - w), region.y + 0.5f * (region.h - h), w, h};
}

const char* key_name(int key) {
  static char buf[16];
  if (const char* n = glfwGetKeyName(key, 0)) return n;
  switch (key) {
    case GLFW_KEY_ENTER: return "Enter";
    case GLFW_KEY_KP_ENTER: return "KP_Enter";
    case GLFW_KEY_ESCAPE: return "Escape";
    case GLFW_KEY_SPACE: return "Space";
    case GLFW_KEY_LEFT: return "Left";
    case GLFW_KEY_RIGHT: return "Right";
    case GLFW_KEY_UP: return "Up";
    case GLFW_KEY_DOWN: return "Down";
    case GLFW_KEY_TAB: return "Tab";
    default: std::snprintf(buf, sizeof buf, "key%d", key); return buf;
  }
}

// Which parameter a matching key changes, and which way.
std::pair<std::string, int> match_key(int key) {
  switch (key) {
    case GLFW_KEY_Q: return {"rho_d", +1};
    case GLFW_KEY_A: return {"rho_d", -1};
    case GLFW_KEY_W: return {"rho_s", +1};
    case GLFW_KEY_S: return {"rho_s", -1};
    case GLFW_KEY_E: return {"alpha", +1};
    case GLFW_KEY_D: return {"alpha", -1};
    default: return {"", 0};
  }
}

}  // namespace

int run_session_window(const Args& args, const Protocol& protocol, Store& store, const std::string& participant,
                       const SessionOptions& options, bool form_given, const std::string& db_path) {
  const Protocol& P = protocol;
  const std::string mode = args.text("present");
  if (mode != "physical" && mode != "screen") return report(Error::bad_input("--present: '" + mode + "' is not physical or screen"));
  const Presentation present = mode == "screen" ? Presentation::Screen : Presentation::Physical;
  // On-screen trials need a stimulus file per geometry and texture, or a built set; check them
  // all now, before the first trial.
  std::map<std::string, LoadedStimulus> stimuli;
  const bool from_set = present == Presentation::Screen && P.screen_set.has_value();
  if (from_set) {
    if (Status s = check_screen_set(P); !s) return report(s.error());
  } else if (present == Presentation::Screen && P.method != Method::Matching) {
    const bool paired_texture = P.method == Method::Paired && P.paired.factor == "texture";
    for (const std::string& g : P.geometries)
      for (const std::string& t : P.textures) {
        auto it = P.screen_files.find(g + "/" + t);
        if (it == P.screen_files.end())
          return report(Error::bad_input(args.positional[0] + ": on-screen presentation needs stimuli.screen." + g + "." +
                                         t + " (a stimulus file); this protocol has none"));
        Result<StimulusSpec> spec = load_stimulus(it->second);
        if (!spec) return report(spec.error());
        Result<LoadedStimulus> loaded = load_stimulus_files(*spec);
        if (!loaded) return report(loaded.error());
        stimuli[g + "/" + t] = std::move(loaded).value();
      }
    if (P.geometries.empty() || (P.textures.empty() && !paired_texture))
      return report(Error::bad_input(args.positional[0] + ": on-screen presentation needs the geometry and texture "
                                     "factors (stimuli.geometries, stimuli.textures) or a stimuli.set"));
  }
  // A match adjusts one live stimulus: the protocol's, or the default scene.
  LoadedStimulus match_stimulus;
  if (P.method == Method::Matching) {
    StimulusSpec spec;
    if (!P.matching.stimulus.empty()) {
      Result<StimulusSpec> s = load_stimulus(P.matching.stimulus);
      if (!s) return report(s.error());
      spec = *s;
    }
    Result<LoadedStimulus> loaded = load_stimulus_files(spec);
    if (!loaded) return report(loaded.error());
    match_stimulus = std::move(loaded).value();
    for (const auto& [level, target] : P.matching.targets)
      if (!target.image.empty() && !std::filesystem::is_regular_file(target.image))
        return report(Error::bad_input(args.positional[0] + ": response.targets." + level + ".image: " + target.image +
                                       " does not exist"));
  }

  Result<SessionRecord> rec = store.open_session(P, participant, "gui", options);
  if (!rec) return report(rec.error());
  Result<std::map<std::string, std::string>> stored_info = store.info(P, participant);
  if (!stored_info) return report(stored_info.error());
  // The form is asked when the protocol has fields, none came with --info and none are stored.
  bool form_open = !P.participant_info.empty() && !form_given && stored_info->empty();
  Result<std::unique_ptr<SessionFiles>> files = open_session_files(args, P, *rec, db_path);
  if (!files) return report(files.error());
  SessionRunner runner(P, store, std::move(rec).value(), present);
  runner.set_log(files->get());
  SessionLog& log = **files;

  Result<std::unique_ptr<GlWindow>> win = create_window(1024, 720, "Lucent session - " + P.name);
  if (!win) return report(win.error());
  GlWindow& window = **win;
  if (args.flag("fullscreen")) {
    // The participant's view: the last monitor (a second one, where there is one), full screen.
    int count = 0;
    GLFWmonitor** monitors = glfwGetMonitors(&count);
    if (count > 0) {
      const GLFWvidmode* vm = glfwGetVideoMode(monitors[count - 1]);
      glfwSetWindowMonitor(window.handle(), monitors[count - 1], 0, 0, vm->width, vm->height, vm->refreshRate);
    }
  }
  int screen_px = 1024;
  if (GLFWmonitor* m = glfwGetPrimaryMonitor())
    if (const GLFWvidmode* vm = glfwGetVideoMode(m)) screen_px = vm->width;
  install_key_queue(window.handle());
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::GetIO().FontGlobalScale = 1.4f;
  ImGui_ImplGlfw_InitForOpenGL(window.handle(), true);
  ImGui_ImplOpenGL3_Init("#version 330");
  StimulusRenderer renderer;

  // Every image a trial can show, preloaded (and corrected for the display profile) before the
  // first trial, so that no trial waits on a file.
  std::map<std::string, Texture> textures;
  GLuint live_texture = 0;  // a calibrated live render's drive values
  auto preload = [&](const std::filesystem::path& f) -> Status {
    if (textures.count(f.string())) return {};
    Result<Image> img = read_image(f);
    if (!img) return img.error();
    const Image shown = for_display(std::move(img).value(), P.display);
    textures[f.string()] = {upload_image(shown, 0), shown.width, shown.height};
    return {};
  };
  auto split_pair = [](const std::string& pair) {
    const size_t bar = pair.find('|');
    return std::make_pair(pair.substr(0, bar), bar == std::string::npos ? pair : pair.substr(bar + 1));
  };
  auto set_image = [&](const Condition& c, const std::string& texture) {
    return screen_set_image(P, c.geometry, texture, c.lighting, c.area);
  };
  if (from_set) {
    size_t n = 0;
    for (const Trial& t : runner.record().schedule.trials) {
      const auto [a, b] = split_pair(t.condition.texture);
      for (const std::string& tex : P.method == Method::Paired && P.paired.factor == "texture" ? std::vector<std::string>{a, b}
                                                                                              : std::vector<std::string>{t.condition.texture})
        if (Status s = preload(set_image(t.condition, tex)); !s) return report(s.error());
      if (++n % 50 == 0) std::printf("preloaded the images of %zu trials\n", n), std::fflush(stdout);
    }
  }
  for (const auto& [level, target] : P.matching.targets)
    if (!target.image.empty())
      if (Status s = preload(target.image); !s) return report(s.error());
  // A set's local area, marked on its whole renders (local_mark.json, written by lucent stimuli
  // build): a local trial shows the whole object with the area ringed, not a zoom.
  struct Mark {
    float u = 0, v = 0, radius = 0;
  };
  std::map<std::string, Mark> marks;
  if (from_set)
    for (const std::string& g : P.geometries) {
      const std::filesystem::path f = *P.screen_set / g / "renders" / "local_mark.json";
      if (!std::filesystem::is_regular_file(f)) continue;
      std::ifstream in(f);
      const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
      if (j.is_discarded() || !j.contains("u") || !j.contains("v") || !j.contains("radius"))
        return report(Error::bad_input(f.string() + ": not a local-area mark (u, v, radius)"));
      marks[g] = {j["u"].get<float>(), j["v"].get<float>(), j["radius"].get<float>()};
      for (const Trial& t : runner.record().schedule.trials)
        if (t.condition.geometry == g && t.condition.area == "local") {
          Condition whole = t.condition;
          whole.set("area", "whole");
          const auto [a, b] = split_pair(whole.texture);
          for (const std::string& tex : P.method == Method::Paired && P.paired.factor == "texture"
                                            ? std::vector<std::string>{a, b}
                                            : std::vector<std::string>{whole.texture})
            if (Status s = preload(set_image(whole, tex)); !s) return report(s.error());
        }
    }

  bool confirm_close = false;
  std::string error, size_note;
  const std::optional<std::string> status_file = args.value("status");
  const std::optional<std::string> shot_dir = args.value("screenshot-dir");
  if (shot_dir)
    if (Status s = ensure_directory(*shot_dir); !s) return report(s.error());
  int shot_trial = -1, onset_trial = -1;
  const bool strip = !args.flag("participant-only");
  std::tuple<int, Stage, const Trial*> last_status{-1, Stage::Welcome, nullptr};
  if (status_file) {
    platform::on_pause_request(on_pause_signal);
    platform::on_stop_request(on_stop_signal);
  }
  // The participant form's text fields.
  std::vector<std::array<char, 128>> form(P.participant_info.size());
  for (auto& f : form) f.fill('\0');
  std::string form_error;
  int focus_field = 0;  // the form field to give the keyboard next frame (-1: none)
  // The trial's response state.
  int state_trial = -1;
  float slider = float(P.slider.start);
  std::vector<double> params;
  std::vector<Response::Step> trajectory;
  float azimuth = 0, elevation = 0;  // the participant's rotation (dynamic view, live renders)
  int view_changes = 0, shot_views = 0;  // rotations of this trial, and how many have a screenshot
  double onset_time = 0, last_frame = glfwGetTime();
  int frames = 0, dropped = 0;

  auto reset_trial_state = [&]() {
    slider = float(P.slider.start);
    params.clear();
    for (const MatchParameter& m : P.matching.parameters) params.push_back(m.start);
    trajectory.clear();
    trajectory.push_back({0.0, params});
    azimuth = elevation = 0;
    view_changes = shot_views = 0;
    frames = dropped = 0;
  };
  auto since_onset_ms = [&]() { return (glfwGetTime() - onset_time) * 1000.0; };
  auto answer_with = [&](Answer a) {
    log.event("frames", std::to_string(frames) + " frames, " + std::to_string(dropped) + " dropped (over 2 refresh periods)");
    Status s = runner.respond(a);
    error = s ? "" : s.error().message;
    if (!s) std::cerr << "lucent session: " << s.error().message << "\n";
  };

  while (true) {
    window.poll_events();
    for (int n = g_pause_requests.exchange(0); n > 0; --n) {
      const Stage st = runner.stage();
      if (st == Stage::Trial || st == Stage::Break) runner.pause();
      else if (st == Stage::Paused) runner.resume();
    }
    if (g_stop_request.exchange(false)) {
      if (runner.stage() != Stage::Finished && runner.stage() != Stage::Aborted) runner.abort().ok();
      glfwSetWindowShouldClose(window.handle(), GLFW_TRUE);
    }
    if (window.should_close()) {
      glfwSetWindowShouldClose(window.handle(), GLFW_FALSE);
      if (runner.stage() == Stage::Finished || runner.stage() == Stage::Aborted) break;
      confirm_close = true;  // closing during a session asks first
    }
    if (const Trial* t = runner.current(); t && t->index != state_trial) {
      state_trial = t->index;
      reset_trial_state();
    }
    std::vector<int> pressed = take_keys();
    if (const Trial* t = runner.current(); t && t->index != onset_trial && !pressed.empty()) {
      // The trial has not been on screen yet: its keys wait for the frame after its onset.
      push_back_keys(pressed);
      pressed.clear();
    }
    for (size_t ki = 0; ki < pressed.size(); ++ki) {
      const int key = pressed[ki];
      const Stage stage_before = runner.stage();
      const Trial* trial_before = runner.current();
      log.event("key", key_name(key));
      if (confirm_close) {
        if (key == GLFW_KEY_Y) {
          runner.abort().ok();
          confirm_close = false;
          glfwSetWindowShouldClose(window.handle(), GLFW_TRUE);
        }
        if (key == GLFW_KEY_N || key == GLFW_KEY_ESCAPE) confirm_close = false;
        continue;
      }
      Status s;
      const Stage st = runner.stage();
      const bool enter = key == GLFW_KEY_ENTER || key == GLFW_KEY_KP_ENTER;
      if (key == GLFW_KEY_ESCAPE) {
        if (st == Stage::Finished || st == Stage::Aborted) glfwSetWindowShouldClose(window.handle(), GLFW_TRUE);
        else confirm_close = true;
      } else if (st == Stage::Welcome && form_open) {
        if (enter) {
          std::map<std::string, std::string> given;
          for (size_t i = 0; i < form.size(); ++i) given[P.participant_info[i].name] = form[i].data();
          Result<std::map<std::string, std::string>> checked = check_participant_info(P, given);
          if (!checked) {
            form_error = checked.error().message;
            log.event("form", "refused: " + form_error);
            // Enter left the field: the keyboard goes back to the field that was refused.
            focus_field = 0;
            for (size_t i = 0; i < P.participant_info.size(); ++i)
              if (form_error.find("participant_info." + P.participant_info[i].name + " ") != std::string::npos) focus_field = int(i);
          } else if (Status r = store.record_info(P, participant, *checked); !r) {
            form_error = r.error().message;
          } else {
            form_open = false;
            form_error.clear();
            log.event("form", "stored");
            s = runner.next();
          }
        }
        // Other keys are the form's typing (ImGui has them).
      } else if (key == GLFW_KEY_SPACE && (st == Stage::Trial || st == Stage::Break)) {
        runner.pause();
      } else if (key == GLFW_KEY_SPACE && st == Stage::Paused) {
        runner.resume();
      } else if (enter && (st == Stage::Welcome || st == Stage::Instructions || st == Stage::Training || st == Stage::Break)) {
        s = runner.next();
      } else if (st == Stage::Trial && onset_trial == runner.current()->index) {
        // Answers count only once the trial has been on screen (its onset taken).
        const Trial& t = *runner.current();
        Answer a;
        switch (P.method) {
          case Method::Rating:
            if ((key >= GLFW_KEY_0 && key <= GLFW_KEY_9) || (key >= GLFW_KEY_KP_0 && key <= GLFW_KEY_KP_9)) {
              const int v = key >= GLFW_KEY_KP_0 ? key - GLFW_KEY_KP_0 : key - GLFW_KEY_0;
              if (P.valid_rating(v)) {
                a.rating = v;
                answer_with(a);
              }
            }
            break;
          case Method::Slider:
            if (key == GLFW_KEY_LEFT || key == GLFW_KEY_RIGHT) {
              slider = float(std::clamp(double(slider) + (key == GLFW_KEY_RIGHT ? 1 : -1) * P.slider.step, P.slider.min, P.slider.max));
              log.event("slider", std::to_string(slider));
            } else if (enter) {
              a.value = double(slider);
              answer_with(a);
            }
            break;
          case Method::Paired: {
            const bool seq = P.paired.sequential;
            const bool shown_both = !seq || since_onset_ms() >= 2500.0;
            if (shown_both && ((!seq && key == GLFW_KEY_LEFT) || (seq && key == GLFW_KEY_1))) {
              a.choice = t.first;
              answer_with(a);
            } else if (shown_both && ((!seq && key == GLFW_KEY_RIGHT) || (seq && key == GLFW_KEY_2))) {
              a.choice = t.second;
              answer_with(a);
            }
            break;
          }
          case Method::Matching: {
            const auto [name, dir] = match_key(key);
            for (size_t i = 0; dir != 0 && i < P.matching.parameters.size(); ++i)
              if (P.matching.parameters[i].name == name) {
                const MatchParameter& m = P.matching.parameters[i];
                params[i] = std::clamp(params[i] + dir * m.step, m.min, m.max);
                trajectory.push_back({since_onset_ms(), params});
              }
            if (enter) {
              for (size_t i = 0; i < params.size(); ++i) a.parameters.push_back({P.matching.parameters[i].name, params[i]});
              a.trajectory = trajectory;
              answer_with(a);
            }
            break;
          }
        }
        // A participant-controlled rotation in dynamic view (live renders).
        if (t.condition.view == "dynamic" && present == Presentation::Screen && !from_set && P.method != Method::Slider &&
            P.method != Method::Paired) {
          const float a0 = azimuth, e0 = elevation;
          if (key == GLFW_KEY_LEFT) azimuth -= 10;
          if (key == GLFW_KEY_RIGHT) azimuth += 10;
          if (key == GLFW_KEY_UP) elevation = std::min(80.0f, elevation + 10);
          if (key == GLFW_KEY_DOWN) elevation = std::max(-80.0f, elevation - 10);
          if (azimuth != a0 || elevation != e0) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "azimuth %+.0f elevation %+.0f", double(azimuth), double(elevation));
            log.event("view", buf);
            ++view_changes;
          }
        }
      }
      if (!s) {
        error = s.error().message;
        std::cerr << "lucent session: " << s.error().message << "\n";
      }
      if (runner.stage() != stage_before || runner.current() != trial_before) {
        push_back_keys(std::vector<int>(pressed.begin() + std::ptrdiff_t(ki) + 1, pressed.end()));
        break;
      }
    }
    if (status_file) {
      const std::tuple<int, Stage, const Trial*> now{runner.answered(), runner.stage(), runner.upcoming()};
      if (now != last_status) {
        if (Status st = write_text_file(*status_file, session_status_json(runner, runner.screen(), participant)); !st)
          std::cerr << "lucent session: " << st.error().message << "\n";
        last_status = now;
      }
    }
    if (window.should_close()) break;

    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    int fw = 0, fh = 0;
    window.framebuffer_size(fw, fh);
    glViewport(0, 0, fw, fh);
    glClearColor(0.12f, 0.12f, 0.13f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const Screen sc = runner.screen();
    const Trial* trial = runner.current();
    const Layout L = layout(fw, fh, trial != nullptr, strip);
    size_note.clear();

    // The stimulus (or the two of a comparison) in the stimulus region, nothing over it.
    if (trial && present == Presentation::Screen) {
      const Condition& c = trial->condition;
      std::vector<std::pair<Box, std::string>> slots;  // region, the texture level shown there
      const bool paired = P.method == Method::Paired;
      if (paired && !P.paired.sequential) {
        const Box& r = L.stimulus;
        slots = {{{r.x, r.y, r.w * 0.5f, r.h}, trial->first}, {{r.x + r.w * 0.5f, r.y, r.w * 0.5f, r.h}, trial->second}};
      } else if (paired) {
        // In sequence: the first for 1 s, a blank 0.5 s, the second for 1 s, then the question.
        const double t = since_onset_ms();
        if (onset_trial != trial->index || t < 1000.0) slots = {{L.stimulus, trial->first}};
        else if (t >= 1500.0 && t < 2500.0) slots = {{L.stimulus, trial->second}};
      } else if (P.method == Method::Matching) {
        slots = {{{L.stimulus.x, L.stimulus.y, L.stimulus.w * 0.5f, L.stimulus.h}, "match"},
                 {{L.stimulus.x + L.stimulus.w * 0.5f, L.stimulus.y, L.stimulus.w * 0.5f, L.stimulus.h}, "target"}};
      } else {
        slots = {{L.stimulus, c.texture}};
      }
      for (const auto& [region, level] : slots) {
        // The condition of this slot: the compared factor set to the slot's level.
        Condition shown = c;
        if (paired) shown.set(P.paired.factor, level);
        if (level == "target") {
          const auto it = P.matching.targets.find(c.level(P.matching.target_factor));
          if (it == P.matching.targets.end()) continue;
          if (!it->second.image.empty()) {
            const Texture& tx = textures[it->second.image];
            const Box b = place(region, tx.w, tx.h, P.display, screen_px, size_note);
            ImGui::GetBackgroundDrawList()->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(tx.id)),
                                                     ImVec2(b.x, b.y), ImVec2(b.x + b.w, b.y + b.h));
          } else {
            ImGui::GetBackgroundDrawList()->AddText(ImVec2(region.x + 20, region.y + region.h * 0.5f),
                                                    IM_COL32(230, 230, 230, 255),
                                                    ("Target: the physical sample " + it->second.sample).c_str());
          }
          continue;
        }
        if (from_set && level != "match") {
          const auto mark = shown.area == "local" ? marks.find(shown.geometry) : marks.end();
          Condition drawn = shown;
          if (mark != marks.end()) drawn.set("area", "whole");
          const Texture& tx = textures[set_image(drawn, drawn.texture).string()];
          const Box b = place(region, tx.w, tx.h, P.display, screen_px, size_note);
          ImDrawList* dl = ImGui::GetBackgroundDrawList();
          dl->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(tx.id)), ImVec2(b.x, b.y), ImVec2(b.x + b.w, b.y + b.h));
          if (mark != marks.end())
            dl->AddCircle(ImVec2(b.x + mark->second.u * b.w, b.y + mark->second.v * b.h), mark->second.radius * b.h,
                          IM_COL32(255, 230, 0, 255), 64, std::max(2.0f, b.h / 160.0f));
          continue;
        }
        LoadedStimulus* stim = nullptr;
        if (level == "match") {
          stim = &match_stimulus;
          for (size_t i = 0; i < params.size(); ++i) {
            const std::string& n = P.matching.parameters[i].name;
            float& f = n == "rho_d" ? stim->spec.material.rho_d : n == "rho_s" ? stim->spec.material.rho_s : stim->spec.material.alpha;
            f = float(params[i]);
          }
        } else {
          auto it = stimuli.find(shown.geometry + "/" + shown.texture);
          if (it == stimuli.end()) continue;
          stim = &it->second;
        }
        const Result<LightingPreset> preset = parse_preset(shown.lighting);  // a booth name that is a preset
        if (!shown.lighting.empty()) stim->spec.lighting = preset.ok() ? preset.value() : LightingPreset::Diffused;
        const StimulusSpec base = stim->spec;
        const bool fit = !P.display.set;
        const Box b = place(region, fit ? int(region.w) : base.width, fit ? int(region.h) : base.height, P.display,
                            screen_px, size_note);
        stim->spec.width = std::max(1, int(b.w));
        stim->spec.height = std::max(1, int(b.h));
        stim->spec.azimuth_deg += azimuth;
        stim->spec.elevation_deg = std::clamp(stim->spec.elevation_deg + elevation, -85.0f, 85.0f);
        const int gx = int(b.x), gy = fh - int(b.y + b.h);
        // A local trial shows the whole object with the stimulus file's local area ringed.
        auto ring_local_area = [&](const StimulusScene& drawn_scene) {
          if (shown.area != "local") return;
          if (!stim->spec.local_target) {
            size_note = "no local area in this stimulus file ([camera] local_target): the whole object is shown unmarked";
            return;
          }
          const Bounds bb = compute_bounds(*stim->mesh);
          const glm::vec3 pt = bb.lo + *stim->spec.local_target * bb.extent();
          const glm::vec4 clip = drawn_scene.camera.projection(b.w / std::max(1.0f, b.h)) * drawn_scene.camera.view() * glm::vec4(pt, 1.0f);
          if (!(clip.w > 0)) return;
          const float u = 0.5f * (clip.x / clip.w + 1.0f), v = 0.5f * (1.0f - clip.y / clip.w);
          ImGui::GetBackgroundDrawList()->AddCircle(ImVec2(b.x + u * b.w, b.y + v * b.h),
                                                    0.5f * stim->spec.local_margin / stim->spec.margin * b.h,
                                                    IM_COL32(255, 230, 0, 255), 64, std::max(2.0f, b.h / 160.0f));
        };
        if (P.display.set) {
          // Calibrated: rendered offscreen in linear light, then each pixel through the screen's
          // inverse response (its gamma or LUT), as the images are.
          const StimulusScene scene = stim->scene();
          Result<RenderOutput> out = renderer.render(scene, {stim->spec.width, stim->spec.height});
          glBindFramebuffer(GL_FRAMEBUFFER, 0);
          glViewport(0, 0, fw, fh);
          if (!out) {
            error = out.error().message;
          } else {
            const float k = std::exp2(stim->spec.exposure);
            Image drive(out->color.width, out->color.height, 3);
            for (int y = 0; y < drive.height; ++y)
              for (int x = 0; x < drive.width; ++x)
                for (int ch = 0; ch < 3; ++ch) drive.at(x, y, ch) = drive_of(out->color.at(x, y, ch) * k, P.display);
            live_texture = upload_image(drive, live_texture);
            ImGui::GetBackgroundDrawList()->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(live_texture)),
                                                     ImVec2(b.x, b.y), ImVec2(b.x + b.w, b.y + b.h));
            ring_local_area(scene);
          }
          stim->spec = base;
          continue;
        }
        glEnable(GL_SCISSOR_TEST);
        glScissor(gx, gy, stim->spec.width, stim->spec.height);
        const StimulusScene scene = stim->scene();
        glClearColor(scene.background.r, scene.background.g, scene.background.b, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glDisable(GL_SCISSOR_TEST);  // the renderer's shadow pass draws into its own target
        glViewport(gx, gy, stim->spec.width, stim->spec.height);
        if (Status s = renderer.draw(scene, {stim->spec.width, stim->spec.height}, stim->spec.exposure); !s) error = s.error().message;
        glViewport(0, 0, fw, fh);
        ring_local_area(scene);
        stim->spec = base;
      }
    }

    // The participant's panel: below the stimulus during a trial, the whole left otherwise.
    ImGui::SetNextWindowPos(ImVec2(L.panel.x, L.panel.y));
    ImGui::SetNextWindowSize(ImVec2(L.panel.w, L.panel.h));
    ImGui::Begin("participant", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove);
    ImGui::SetWindowFontScale(1.3f);
    ImGui::TextUnformatted(sc.title.c_str());
    wrapped(sc.participant_text);
    std::string keys;
    for (const std::string& k : sc.keys) keys += (keys.empty() ? "" : "    ") + k;
    if (!strip) ImGui::TextDisabled("%s", keys.c_str());
    if (sc.stage == Stage::Welcome && form_open) {
      ImGui::Separator();
      ImGui::TextUnformatted("About you (Tab: next field, Enter: continue)");
      for (size_t i = 0; i < form.size(); ++i) {
        const InfoField& f = P.participant_info[i];
        std::string label = f.label + (f.required ? " *" : "");
        if (f.type == "choice") {
          std::string opts;
          for (const std::string& o : f.options) opts += (opts.empty() ? "" : " / ") + o;
          label += " (" + opts + ")";
        }
        if (int(i) == focus_field) {
          ImGui::SetKeyboardFocusHere();
          focus_field = -1;
        }
        ImGui::InputText((label + "##" + f.name).c_str(), form[i].data(), form[i].size());
      }
      if (!form_error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", form_error.c_str());
    }
    if (sc.stage == Stage::Trial) {
      if (P.method == Method::Rating) {
        for (const ScaleLevel& l : P.scale) {
          const std::string label = std::to_string(l.value) + (l.label.empty() ? "" : " " + l.label);
          if (ImGui::Button(label.c_str()) && onset_trial == trial->index) {
            Answer a;
            a.rating = l.value;
            answer_with(a);
          }
          ImGui::SameLine();
        }
        ImGui::NewLine();
      } else if (P.method == Method::Slider) {
        ImGui::TextUnformatted(P.slider.min_label.c_str());
        ImGui::SameLine();
        ImGui::SetNextItemWidth(L.panel.w * 0.6f);
        const float lo = float(P.slider.min), hi = float(P.slider.max);
        ImGui::SliderFloat("##slider", &slider, lo, hi, "%.1f");
        ImGui::SameLine();
        ImGui::TextUnformatted(P.slider.max_label.c_str());
        if (ImGui::Button("Confirm") && onset_trial == trial->index) {
          Answer a;
          a.value = double(slider);
          answer_with(a);
        }
      } else if (P.method == Method::Matching) {
        for (size_t i = 0; i < params.size(); ++i)
          ImGui::Text("%s = %.3f", P.matching.parameters[i].name.c_str(), params[i]);
      }
    }
    ImGui::End();
    if (strip) {
      ImGui::SetNextWindowPos(ImVec2(L.strip.x, L.strip.y));
      ImGui::SetNextWindowSize(ImVec2(L.strip.w, L.strip.h));
      ImGui::Begin("experimenter", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove);
      ImGui::Text("Experimenter | %s | %d / %d | %s", participant.c_str(), runner.answered(), runner.total(), stage_name(sc.stage));
      ImGui::ProgressBar(runner.total() ? float(runner.answered()) / float(runner.total()) : 0.0f);
      if (!sc.experimenter_text.empty()) wrapped(sc.experimenter_text);
      if (const Trial* next = runner.upcoming(); next && sc.stage != Stage::Trial)
        wrapped("Next: " + (next->condition.geometry.empty() ? next->condition.describe()
                                                             : sample_of(next->condition) + " under " + next->condition.lighting + " lighting"));
      wrapped(keys);
      if (!size_note.empty()) ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "%s", size_note.c_str());
      if (!error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", error.c_str());
      ImGui::End();
    }
    if (confirm_close) {
      ImGui::SetNextWindowPos(ImVec2(float(fw) * 0.25f, float(fh) * 0.4f));
      ImGui::Begin("Close the session?", nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoMove);
      ImGui::TextUnformatted("Stop now? Every answer given so far is kept; running the same participant");
      ImGui::TextUnformatted("again resumes at the first unanswered trial.   Y: stop    N: go on");
      ImGui::End();
    }
    ImGui::Render();
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    if (const Trial* t = runner.current(); shot_dir && t && t->index != shot_trial && error.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "trial-%03d.png", t->index);
      if (Status s = write_image(std::filesystem::path(*shot_dir) / name, read_framebuffer(fw, fh)); !s)
        std::cerr << "lucent session: " << s.error().message << "\n";
      shot_trial = t->index;
    } else if (t && shot_dir && shot_views < view_changes && error.empty()) {
      // A rotated view is recorded too: trial-NNN-viewKK.png.
      char name[40];
      std::snprintf(name, sizeof name, "trial-%03d-view%02d.png", t->index, view_changes);
      if (Status s = write_image(std::filesystem::path(*shot_dir) / name, read_framebuffer(fw, fh)); !s)
        std::cerr << "lucent session: " << s.error().message << "\n";
      shot_views = view_changes;
    }
    window.swap_buffers();
    // The onset is the swap that first showed the trial; frame intervals over two refresh
    // periods (60 Hz) count as dropped.
    const double now = glfwGetTime();
    if (const Trial* t = runner.current()) {
      if (t->index != onset_trial) {
        glFinish();
        runner.mark_onset();
        onset_time = glfwGetTime();
        onset_trial = t->index;
      } else {
        ++frames;
        if (now - last_frame > 2.0 / 60.0) ++dropped;
      }
    }
    last_frame = now;
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  if (status_file) (void)write_text_file(*status_file, session_status_json(runner, runner.screen(), participant));
  std::printf("session %lld: %d / %d answered, %s\n", static_cast<long long>(runner.record().id), runner.answered(),
              runner.total(), stage_name(runner.stage()));
  if (!(*files)->error().empty()) std::fprintf(stderr, "lucent session: warning: %s\n", (*files)->error().c_str());
  return kOk;
}

}  // namespace lucent::cli
