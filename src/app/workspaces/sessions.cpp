// The Sessions workspace: a session runs in a process and window of its own (the participant's
// view); this one is the experimenter's, from the session's status file, with pause and stop.
#include "app/workspaces/workspace.h"
#include "core/resources.h"
#include "core/platform.h"

#include <cstdio>

#include <GLFW/glfw3.h>
#include <nlohmann/json.hpp>

namespace lucent::cli::app {

namespace {

class SessionsWorkspace final : public Workspace {
 public:
  SessionsWorkspace(Shared& s, const Args& args) : s_(s), status_path_(s.out / "session-status.json") {
    std::snprintf(protocol_path_, sizeof protocol_path_, "%s",
                  find_resource(args.text("protocol")).c_str());
    std::snprintf(participant_, sizeof participant_, "%s", args.text("participant").c_str());
  }
  const char* name() const override { return "Sessions"; }

  bool key(int key) override {
    if (key == GLFW_KEY_S && !child_.running()) start_session();
    else if (key == GLFW_KEY_SPACE && child_.running()) platform::request_pause(child_);
    else if (key == GLFW_KEY_X && child_.running()) platform::request_stop(child_);
    else return false;
    return true;
  }

  void tick() override {
    if (const std::optional<int> code = platform::poll_exit(child_))
      status_ = std::string("session ended (") + (*code == 0 ? "saved" : "failed") + ")";
  }

  std::string closing_note() const override {
    if (!child_.running()) return {};
    return "A session is running in the participant's window. Every answer given is already stored,\n"
           "and the session goes on in its own window; it resumes where it stopped if closed later.";
  }

  void draw_panel(const Frame&) override {
    ImGui::InputText("protocol", protocol_path_, sizeof protocol_path_);
    ImGui::InputText("database", s_.db_path, sizeof s_.db_path);
    ImGui::InputText("participant", participant_, sizeof participant_);
    ImGui::Checkbox("participant's view full screen on the last monitor", &fullscreen_);
    if (!child_.running() && ImGui::Button("Start the session (S)")) start_session();
    ImGui::TextWrapped("%s", status_.c_str());
    std::error_code ec;
    if (std::filesystem::exists(status_path_, ec) && std::filesystem::last_write_time(status_path_, ec) != status_stamp_) {
      status_stamp_ = std::filesystem::last_write_time(status_path_, ec);
      nlohmann::json j = nlohmann::json::parse(read_text(status_path_), nullptr, false);
      if (!j.is_discarded()) view_ = j;
    }
    if (view_.is_object()) {
      const int answered = view_.value("answered", 0), total = view_.value("total", 0);
      ImGui::Text("participant %s | %d / %d answered | %s", view_.value("participant", std::string()).c_str(), answered,
                  total, view_.value("stage", std::string()).c_str());
      ImGui::ProgressBar(total > 0 ? float(answered) / float(total) : 0.0f, ImVec2(400, 0));
      const std::string todo = view_.value("experimenter", std::string());
      if (!todo.empty()) ImGui::TextWrapped("%s", todo.c_str());
      const std::string next = view_.value("next", std::string());
      if (!next.empty()) ImGui::TextWrapped("Next sample to place: %s", next.c_str());
    }
    if (child_.running()) {
      if (ImGui::Button("Pause / resume (Space)")) platform::request_pause(child_);
      ImGui::SameLine();
      if (ImGui::Button("Stop the session (X); every answer given is kept")) platform::request_stop(child_);
    }
    ImGui::TextWrapped("The participant's window shows one thing at a time; keys 0-6 rate, Space pauses, Esc asks "
                       "before stopping, and every answer is stored before the next trial.");
  }

 private:
  void start_session() {
    std::error_code ec;
    const std::filesystem::path self = platform::executable_path();
    if (self.empty()) return;
    std::filesystem::remove(status_path_, ec);
    // Full screen, the participant's window shows nothing else.
    std::vector<std::string> argv_s = {self.string(), "session", protocol_path_, "--participant", participant_,
                                       "--db", s_.db_path, "--status", status_path_.string()};
    if (fullscreen_) {
      argv_s.push_back("--fullscreen");
      argv_s.push_back("--participant-only");
    }
    child_ = platform::spawn(argv_s);
    status_ = std::string("session of ") + participant_ + " running in its own window (the participant's view)";
  }

  Shared& s_;
  const std::filesystem::path status_path_;
  char protocol_path_[1024] = {0}, participant_[128] = {0};
  bool fullscreen_ = false;
  platform::Child child_;
  std::string status_;
  nlohmann::json view_;  // the session's last status
  std::filesystem::file_time_type status_stamp_{};
};

}  // namespace

std::unique_ptr<Workspace> make_sessions_workspace(Shared& s, const Args& args) {
  return std::make_unique<SessionsWorkspace>(s, args);
}

}  // namespace lucent::cli::app
