// `lucent session` and `lucent import`: thin shells over the session runner and the store.
// The headless driver and the ImGui screens call the same SessionRunner.
#include "render/gl.h"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <atomic>
#include <csignal>
#include <map>
#include <sstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "core/hash.h"
#include "app/gl_image.h"
#include "app/key_queue.h"
#include "app/scene_input.h"
#include "core/atomic_file.h"
#include "experiment/responses_csv.h"
#include "experiment/session.h"
#include "experiment/session_files.h"
#include "io/image_io.h"
#include "render/gl_context.h"

namespace lucent::cli {

using namespace lucent::experiment;

namespace {

struct Opened {
  Protocol protocol;
  std::unique_ptr<Store> store;
};

Result<Opened> open_protocol_and_db(const Args& args) {
  Result<Protocol> p = load_protocol(args.positional[0]);
  if (!p) return p.error();
  auto db = args.value("db");
  if (!db) return Error::bad_input("--db DB is required (the SQLite file that keeps every response)");
  Result<std::unique_ptr<Store>> store = Store::open(*db);
  if (!store) return store.error();
  return Opened{std::move(p).value(), std::move(store).value()};
}

// --info key=value,key=value, checked against the protocol's participant_info fields. A simulated
// observer without --info fills the form itself (the first option, the lowest number, "simulated").
Result<std::map<std::string, std::string>> participant_form(const Args& args, const Protocol& p, bool simulate) {
  std::map<std::string, std::string> given;
  if (auto info = args.value("info")) {
    std::stringstream ss(*info);
    for (std::string item; std::getline(ss, item, ',');) {
      const size_t eq = item.find('=');
      if (eq == std::string::npos || eq == 0)
        return Error::bad_input("--info: '" + item + "' is not key=value").with_setting("info");
      given[item.substr(0, eq)] = item.substr(eq + 1);
    }
  } else if (simulate) {
    for (const InfoField& f : p.participant_info)
      given[f.name] = f.type == "choice" ? f.options.front()
                      : f.type == "text" ? "simulated"
                                         : std::to_string(long(std::max(f.min > -1e299 ? f.min : 0.0, 0.0)));
  }
  return check_participant_info(p, given);
}

// The session's options from the command line: --rerun, --seed, --latin-row, the form.
Result<SessionOptions> session_options(const Args& args, const Protocol& p, const std::string& participant,
                                       const std::map<std::string, std::string>& info) {
  SessionOptions o;
  o.rerun = args.flag("rerun");
  o.info = info;
  if (args.value("seed")) {
    Result<long> s = args.integer("seed", 0, 0, 1L << 62);
    if (!s) return s.error();
    o.seed = uint64_t(*s);
  }
  if (auto row = args.value("latin-row")) {
    if (*row == "participant") {
      Result<int> r = latin_row_for(participant);
      if (!r) return r.error();
      o.latin_row = *r;
    } else {
      Result<long> r = args.integer("latin-row", 0, 0, 1000000);
      if (!r) return r.error();
      o.latin_row = int(*r);
    }
  }
  (void)p;
  return o;
}

// The per-session CSV and event log, beside the database unless --data-dir says where.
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

int run_headless(const Args& args, Opened& o, const std::string& participant) {
  const bool simulate = args.value("simulate").has_value();
  Result<long> sim_seed = args.integer("simulate", 0, 0, 1L << 62);
  if (!sim_seed) return report(sim_seed.error());
  Result<std::map<std::string, std::string>> form = participant_form(args, o.protocol, simulate);
  if (!form) return report(form.error());
  Result<SessionOptions> opts = session_options(args, o.protocol, participant, *form);
  if (!opts) return report(opts.error());
  // Answers by condition, from the responses file (the import format), for this participant.
  std::map<std::string, std::vector<Store::ImportRow>> answers;
  if (!simulate) {
    auto file = args.value("responses");
    if (!file) return report(Error::bad_input("--headless needs --responses FILE.csv or --simulate SEED"));
    Result<std::vector<Store::ImportRow>> rows = read_responses(o.protocol, *file);
    if (!rows) return report(rows.error());
    for (Store::ImportRow& r : *rows)
      if (r.participant == participant) answers[r.condition.describe()].push_back(r);
    if (answers.empty())
      return report(Error::bad_input(*file + ": no rows for participant '" + participant + "'"));
  }
  Result<SessionRecord> rec = o.store->open_session(o.protocol, participant, simulate ? "simulated" : "headless", *opts);
  if (!rec) return report(rec.error());
  const bool resumed = !rec->answered.empty();
  Result<std::unique_ptr<SessionFiles>> files = open_session_files(args, o.protocol, *rec, *args.value("db"));
  if (!files) return report(files.error());
  SessionRunner runner(o.protocol, *o.store, std::move(rec).value());
  runner.set_log(files->get());
  std::printf("session %lld: participant %s, %s (%s), %d trials, Latin-square row %d%s\n",
              static_cast<long long>(runner.record().id), participant.c_str(), o.protocol.name.c_str(),
              method_name(o.protocol.method), runner.total(), runner.record().schedule.latin_row,
              resumed ? (", resumed at " + std::to_string(runner.answered()) + " answered").c_str() : "");
  std::fflush(stdout);  // progress is visible even if the process is killed
  for (int i = 0; i < 3; ++i)
    if (Status s = runner.next(); !s) return report(s.error());  // welcome, instructions, training
  std::map<std::string, size_t> used;
  while (runner.stage() != Stage::Finished) {
    if (runner.stage() == Stage::Break) {
      if (Status s = runner.next(); !s) return report(s.error());
      continue;
    }
    const Trial& t = *runner.current();
    Answer answer;
    if (simulate) {
      // One observer per seed and participant: the same seed simulates a different person per ID.
      answer = simulated_answer(o.protocol, t, mix64(uint64_t(*sim_seed)) ^ Fnv1a().add(participant.data(), participant.size()).h);
    } else {
      auto& list = answers[t.condition.describe()];
      size_t& k = used[t.condition.describe()];
      // Repetitions of a condition take the file's rows for it in order.
      size_t skip = size_t(t.repetition);
      if (skip >= list.size() || k > skip) skip = k;
      if (skip >= list.size())
        return report(Error::bad_input(*args.value("responses") + (o.protocol.method == Method::Slider ? ": no value for trial " : ": no rating for trial ") + std::to_string(t.index) +
                                       " (" + t.condition.describe() + ", repetition " +
                                       std::to_string(t.repetition + 1) + "); the session stops here and resumes later"));
      if (list[skip].value) answer.value = list[skip].value;
      else answer.rating = list[skip].rating;
      answer.rt_ms = list[skip].rt_ms;
      k = skip + 1;
    }
    if (Status s = runner.respond(answer); !s) return report(s.error());
    if (runner.answered() % 20 == 0 || runner.stage() == Stage::Finished)
      std::printf("  %d / %d answered\n", runner.answered(), runner.total()), std::fflush(stdout);
  }
  std::printf("finished: %d responses stored in %s\n", runner.answered(), o.store->path().c_str());
  std::printf("session files: %s, %s\n", (*files)->csv_path().c_str(), (*files)->events_path().c_str());
  if (!(*files)->error().empty()) std::fprintf(stderr, "lucent session: warning: %s\n", (*files)->error().c_str());
  return kOk;
}

void wrapped(const std::string& text) { ImGui::TextWrapped("%s", text.c_str()); }

// The experimenter's remote controls when the app runs the session (--status): SIGUSR1 pauses or
// resumes, SIGTERM stops the session the way Esc + Y does (every answer given is kept).
std::atomic<int> g_pause_requests{0};
std::atomic<bool> g_stop_request{false};
extern "C" void on_pause_signal(int) { g_pause_requests.fetch_add(1); }
extern "C" void on_stop_signal(int) { g_stop_request.store(true); }

// What the experimenter's view shows, as JSON (written whole, replaced when it changes).
std::string session_status_json(const SessionRunner& runner, const Screen& sc, const std::string& participant) {
  nlohmann::json j = {{"participant", participant}, {"answered", runner.answered()}, {"total", runner.total()},
                      {"stage", stage_name(sc.stage)}, {"experimenter", sc.experimenter_text}};
  if (const Trial* next = runner.upcoming())
    j["next"] = next->condition.geometry + "_" + next->condition.texture + " under " + next->condition.lighting + " lighting";
  return j.dump(2) + "\n";
}

int run_gui(const Args& args, Opened& o, const std::string& participant) {
  const std::string mode = args.text("present");
  if (mode != "physical" && mode != "screen") return report(Error::bad_input("--present: '" + mode + "' is not physical or screen"));
  const Presentation present = mode == "screen" ? Presentation::Screen : Presentation::Physical;
  // On-screen trials need a stimulus file per geometry and texture; check them all now.
  std::map<std::string, LoadedStimulus> stimuli;
  const bool from_set = present == Presentation::Screen && o.protocol.screen_set.has_value();
  if (from_set) {  // a built stimulus set: every render a trial needs must be there
    if (Status s = check_screen_set(o.protocol); !s) return report(s.error());
  } else if (present == Presentation::Screen) {
    for (const std::string& g : o.protocol.geometries)
      for (const std::string& t : o.protocol.textures) {
        auto it = o.protocol.screen_files.find(g + "/" + t);
        if (it == o.protocol.screen_files.end())
          return report(Error::bad_input(args.positional[0] + ": on-screen presentation needs stimuli.screen." + g + "." +
                                         t + " (a stimulus file); this protocol has none"));
        Result<StimulusSpec> spec = load_stimulus(it->second);
        if (!spec) return report(spec.error());
        Result<LoadedStimulus> loaded = load_stimulus_files(*spec);
        if (!loaded) return report(loaded.error());
        stimuli[g + "/" + t] = std::move(loaded).value();
      }
  }
  Result<SessionRecord> rec = o.store->open_session(o.protocol, participant, "gui", args.flag("rerun"));
  if (!rec) return report(rec.error());
  SessionRunner runner(o.protocol, *o.store, std::move(rec).value(), present);
  GLuint shown_texture = 0;  // the stimulus set's render now on screen
  int shown_w = 0, shown_h = 0;
  std::filesystem::path shown_file;

  Result<std::unique_ptr<GlWindow>> win = create_window(1024, 720, "Lucent session - " + o.protocol.name);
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
  install_key_queue(window.handle());
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::GetIO().FontGlobalScale = 1.4f;
  ImGui_ImplGlfw_InitForOpenGL(window.handle(), true);
  ImGui_ImplOpenGL3_Init("#version 330");
  StimulusRenderer renderer;
  bool confirm_close = false;
  std::string error;
  // With --status FILE the app is the experimenter's view: the status goes to FILE, the app's
  // pause and stop arrive as signals, and --participant-only leaves the strip out of this window.
  const std::optional<std::string> status_file = args.value("status");
  // With --screenshot-dir DIR, the first frame of each trial as trial-NNN.png (NNN its index):
  // a record of what the participant was shown.
  const std::optional<std::string> shot_dir = args.value("screenshot-dir");
  if (shot_dir)
    if (Status s = ensure_directory(*shot_dir); !s) return report(s.error());
  int shot_trial = -1;
  const bool strip = !args.flag("participant-only");
  // What the status says changes only with the answers, the stage or the trial coming next.
  std::tuple<int, Stage, const Trial*> last_status{-1, Stage::Welcome, nullptr};
  if (status_file) {
    std::signal(SIGUSR1, on_pause_signal);
    std::signal(SIGTERM, on_stop_signal);
  }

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
    const std::vector<int> pressed = take_keys();
    for (size_t ki = 0; ki < pressed.size(); ++ki) {
      const int key = pressed[ki];
      // A key that moves the session on (a rating, Enter) lets the next screen be drawn before the
      // keys after it are handled: each trial is on screen for at least a frame before it can be
      // answered, and its screenshot and onset belong to it.
      const Stage stage_before = runner.stage();
      const Trial* trial_before = runner.current();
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
      if (key == GLFW_KEY_ESCAPE) {
        if (st == Stage::Finished || st == Stage::Aborted) glfwSetWindowShouldClose(window.handle(), GLFW_TRUE);
        else confirm_close = true;
      } else if (key == GLFW_KEY_SPACE && (st == Stage::Trial || st == Stage::Break)) {
        runner.pause();
      } else if (key == GLFW_KEY_SPACE && st == Stage::Paused) {
        runner.resume();
      } else if ((key == GLFW_KEY_ENTER || key == GLFW_KEY_KP_ENTER) &&
                 (st == Stage::Welcome || st == Stage::Instructions || st == Stage::Training || st == Stage::Break)) {
        s = runner.next();
      } else if (st == Stage::Trial && ((key >= GLFW_KEY_0 && key <= GLFW_KEY_9) || (key >= GLFW_KEY_KP_0 && key <= GLFW_KEY_KP_9))) {
        const int v = key >= GLFW_KEY_KP_0 ? key - GLFW_KEY_KP_0 : key - GLFW_KEY_0;
        if (o.protocol.valid_rating(v)) s = runner.rate(v);
      }
      error = s ? "" : s.error().message;
      if (!s) std::cerr << "lucent session: " << s.error().message << "\n";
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
    if (from_set && runner.current()) {
      // The set's render of this condition, aspect-fitted behind the panels.
      const Condition& c = runner.current()->condition;
      const std::filesystem::path file = screen_set_image(o.protocol, c.geometry, c.texture, c.lighting, c.area);
      if (file != shown_file) {
        Result<Image> img = read_image(file);
        if (!img) {
          error = img.error().message;
        } else {
          shown_texture = upload_image(*img, shown_texture);
          shown_w = img->width;
          shown_h = img->height;
          shown_file = file;
        }
      }
      if (shown_texture && shown_w > 0) {
        const float scale = std::min(float(fw) / float(shown_w), float(fh) / float(shown_h));
        const float w = float(shown_w) * scale, h = float(shown_h) * scale, x0 = 0.5f * (float(fw) - w), y0 = 0.5f * (float(fh) - h);
        ImGui::GetBackgroundDrawList()->AddImage(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(shown_texture)),
                                                 ImVec2(x0, y0), ImVec2(x0 + w, y0 + h));
      }
    } else if (present == Presentation::Screen && runner.current()) {
      const Condition& c = runner.current()->condition;
      LoadedStimulus& stim = stimuli[c.geometry + "/" + c.texture];
      const Result<LightingPreset> preset = parse_preset(c.lighting);  // a booth name that is a preset
      stim.spec.lighting = preset.ok() ? preset.value() : LightingPreset::Diffused;
      stim.spec.width = fw;
      stim.spec.height = fh;
      if (Status s = renderer.draw(stim.scene(), {fw, fh}, stim.spec.exposure); !s) error = s.error().message;
    }
    // The participant's panel (big text, nothing else), and a small experimenter strip.
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(float(fw), float(fh) * 0.22f));
    ImGui::Begin("participant", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove);
    ImGui::SetWindowFontScale(1.3f);
    ImGui::TextUnformatted(sc.title.c_str());
    wrapped(sc.participant_text);
    std::string keys;  // what each key does now: in the experimenter strip, or here when it is left out
    for (const std::string& k : sc.keys) keys += (keys.empty() ? "" : "    ") + k;
    if (!strip) ImGui::TextDisabled("%s", keys.c_str());
    if (sc.stage == Stage::Trial) {
      for (const ScaleLevel& l : o.protocol.scale) {
        const std::string label = std::to_string(l.value) + (l.label.empty() ? "" : " " + l.label);
        if (ImGui::Button(label.c_str())) {
          Status s = runner.rate(l.value);
          error = s ? "" : s.error().message;
        }
        ImGui::SameLine();
      }
      ImGui::NewLine();
    }
    ImGui::End();
    if (strip) {
      ImGui::SetNextWindowPos(ImVec2(0, float(fh) * 0.78f));
      ImGui::SetNextWindowSize(ImVec2(float(fw), float(fh) * 0.22f));
      ImGui::Begin("experimenter", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove);
      ImGui::Text("Experimenter | participant %s | %d / %d answered | %s", participant.c_str(), runner.answered(),
                  runner.total(), stage_name(sc.stage));
      ImGui::ProgressBar(runner.total() ? float(runner.answered()) / float(runner.total()) : 0.0f);
      if (!sc.experimenter_text.empty()) wrapped(sc.experimenter_text);
      if (const Trial* next = runner.upcoming(); next && sc.stage != Stage::Trial)
        wrapped("Next sample: " + next->condition.geometry + "_" + next->condition.texture + " under " +
                next->condition.lighting + " lighting");
      ImGui::TextUnformatted(keys.c_str());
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
    }
    window.swap_buffers();
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  if (status_file) (void)write_text_file(*status_file, session_status_json(runner, runner.screen(), participant));
  std::printf("session %lld: %d / %d answered, %s\n", static_cast<long long>(runner.record().id), runner.answered(),
              runner.total(), stage_name(runner.stage()));
  return kOk;
}

}  // namespace

int run_session(const Args& args) {
  auto participant = args.value("participant");
  if (!participant || participant->empty()) return report(Error::bad_input("--participant ID is required"));
  Result<Opened> o = open_protocol_and_db(args);
  if (!o) return report(o.error());
  if (args.flag("headless") || args.value("simulate")) return run_headless(args, *o, *participant);
  return run_gui(args, *o, *participant);
}

int run_import(const Args& args) {
  auto csv = args.value("csv");
  if (!csv) return report(Error::bad_input("--csv FILE is required"));
  Result<Opened> o = open_protocol_and_db(args);
  if (!o) return report(o.error());
  Result<std::vector<Store::ImportRow>> rows = read_responses(o->protocol, *csv);
  if (!rows) return report(rows.error());
  if (Status s = o->store->import_rows(o->protocol, *rows, *csv); !s) return report(s.error());
  std::map<std::string, int> per;
  for (const auto& r : *rows) ++per[r.participant];
  std::printf("imported %zu responses of %zu participants into %s\n", rows->size(), per.size(), o->store->path().c_str());
  return kOk;
}

}  // namespace lucent::cli
