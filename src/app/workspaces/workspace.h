// The application's workspaces (`lucent app`): each is one file over a small shared state (the
// output folder, the one job at a time, the renderer), with its own keys, panel and view. The
// window's loop (cmd_app.cpp) owns the tabs, the job line, the global keys and closing.
#pragma once

#include "render/gl.h"

#include <imgui.h>

#include <atomic>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "app/cli.h"
#include "core/image.h"
#include "core/result.h"
#include "render/stimulus_renderer.h"

namespace lucent::cli::app {

// One piece of long work on a worker thread, below the window's priority; its outcome is the
// panel's job line and a line of the app's log.
struct Job {
  std::thread thread;
  std::atomic<bool> running{false}, cancel{false};
  std::atomic<double> fraction{0};
  std::mutex m;
  std::string phase, result;  // result: the last outcome, for the panel
  void start(const std::string& name, std::function<Status()> work);
  void progress(const char* p, double f);
  void set_result(std::string r);
  ~Job();
};

// An image shown in a panel: read on a thread of its own when its file changes (a large PNG takes
// longer than a frame), uploaded when ready; the previous one stays on screen meanwhile.
struct Picture {
  std::filesystem::path file;
  std::filesystem::file_time_type stamp{};
  GLuint texture = 0;
  int w = 0, h = 0;
  std::future<Result<Image>> pending;
  void show(const std::filesystem::path& f, float max_w);
};

// What every workspace may use.
struct Shared {
  std::filesystem::path out;  // results/app unless --out
  Job job;
  StimulusRenderer renderer;
  char db_path[1024] = {0};  // the sessions' database, written by Sessions and read by Results
};

// The window's size in pixels, for one frame.
struct Frame {
  int width = 0, height = 0;
};

class Workspace {
 public:
  virtual ~Workspace() = default;
  virtual const char* name() const = 0;
  // Applies a key pressed while this workspace is shown; false when it is not one of its keys.
  virtual bool key(int key) = 0;
  // The mouse dragged over the workspace's view by (dx, dy) pixels.
  virtual void drag(float, float) {}
  // The panel's height at the top; the workspace's own view has the rest of the window below it.
  virtual float panel_height(const Frame& f) const { return float(f.height); }
  // GL drawing of the view below the panel, before the panels.
  virtual void draw_view(const Frame&) {}
  // The workspace's controls, inside the panel.
  virtual void draw_panel(const Frame& f) = 0;
  // Windows and marks drawn over the rest, after the panel.
  virtual void draw_overlay(const Frame&) {}
  // Called every frame, shown or not (a session's process is watched from here).
  virtual void tick() {}
  // What closing the window would interrupt besides a job (empty: nothing).
  virtual std::string closing_note() const { return {}; }
};

std::unique_ptr<Workspace> make_stimulus_workspace(Shared& s);
std::unique_ptr<Workspace> make_bake_workspace(Shared& s, const Args& args, int resolution, int samples);
std::unique_ptr<Workspace> make_export_workspace(Shared& s, float size_mm);
std::unique_ptr<Workspace> make_sessions_workspace(Shared& s, const Args& args);
std::unique_ptr<Workspace> make_results_workspace(Shared& s);

// The text of a small file (empty when it cannot be read).
std::string read_text(const std::filesystem::path& p);

}  // namespace lucent::cli::app
