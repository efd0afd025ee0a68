// The session runner: a state machine without UI code. The ImGui screens and the headless
// driver both call it, so they share every line of session logic.
//
//   Welcome -> Instructions -> Training -> Trial <-> Break -> ... -> Finished
//   (Pause from any stage but the end; Abort from any stage: stored responses stay.)
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "experiment/protocol.h"
#include "experiment/store.h"

namespace lucent::experiment {

enum class Stage { Welcome, Instructions, Training, Trial, Break, Paused, Finished, Aborted };
const char* stage_name(Stage s);

enum class Presentation { Physical, Screen };

// What a screen shows, for whichever UI draws it.
struct Screen {
  Stage stage = Stage::Welcome;
  std::string title;
  std::string participant_text;   // what the participant reads
  std::string experimenter_text;  // what the experimenter must do (place sample, set lighting)
  std::vector<std::string> keys;  // "0-6: rate", "Space: pause", ...
};

// A trial's answer, whatever the method (see Response).
struct Answer {
  std::optional<int> rating;
  std::optional<double> value;
  std::string choice;
  std::vector<std::pair<std::string, double>> parameters;
  std::vector<Response::Step> trajectory;
  double rt_ms = -1.0;  // < 0: measured from the trial's onset
};

// Where a session's events and committed responses go besides the database (the per-session
// CSV and event log, session_files.h). The runner calls it after each commit and stage change.
class SessionLog {
 public:
  virtual ~SessionLog() = default;
  virtual void response(const Trial& trial, const Response& r) = 0;
  virtual void event(const std::string& kind, const std::string& detail) = 0;
};

class SessionRunner {
 public:
  SessionRunner(const Protocol& protocol, Store& store, SessionRecord record, Presentation mode = Presentation::Physical);

  Stage stage() const { return stage_; }
  const Trial* current() const;             // the trial on screen (Trial stage), else nullptr
  const Trial* upcoming() const;            // the next trial to run (for the experimenter)
  int answered() const { return int(record_.answered.size()); }
  int total() const { return int(record_.schedule.trials.size()); }
  const SessionRecord& record() const { return record_; }
  Screen screen() const;

  // Welcome -> Instructions -> Training -> the first unanswered trial; Break -> the next trial.
  Status next();
  // Commits the rating of the current trial (durably), then shows the next trial, a break, or
  // the end. rt_ms < 0: measured from when the trial was shown.
  Status rate(int rating, double rt_ms = -1.0);
  // The same for any method: checked against the protocol's method and the trial.
  Status respond(const Answer& answer);
  // The trial's onset is now (the UI calls it after the buffer swap that first showed it).
  void mark_onset();
  void set_log(SessionLog* log) { log_ = log; }
  SessionLog* log() const { return log_; }
  void pause();
  void resume();
  Status abort();

 private:
  Status enter_trial_or_finish();

  const Protocol& protocol_;
  Store& store_;
  SessionRecord record_;
  Presentation mode_;
  Stage stage_ = Stage::Welcome, before_pause_ = Stage::Welcome;
  int trial_ = -1;  // index into the schedule while in Trial
  int since_break_ = 0;
  std::string shown_at_;
  std::chrono::steady_clock::time_point shown_clock_{};
  SessionLog* log_ = nullptr;
};

// A simulated observer (for demos and tests), calibrated to the printing paper: in a condition the
// paper ran, its expected rating is the paper's mean (Table 1 for fixed view, Table 4's per-geometry
// mean for dynamic view; mapped from 0..6 onto the protocol's scale), elsewhere an additive model
// of the paper's main effects. A rating is a latent value, normal about a mean chosen so that the
// ratings snapped to the scale average to the target (the scale's ends censor them), with SD 0.5
// of one scale step for the observer's own bias (fixed by the seed: one seed, one participant) and
// 0.9 for the trial. The same for the same seed and trial whatever interrupted the session.
int simulated_rating(const Protocol& protocol, const Trial& trial, uint64_t seed);
// The paper's mean for a condition (0..6), or -1 where the paper has none.
double paper_cell_mean(const Condition& c);
// The simulated observer's expected rating for a condition, on the protocol's scale.
double simulated_mean(const Protocol& protocol, const Condition& c);
// The same observer answering the other methods, from the same latent impression (0..6, the
// paper's mean or the additive model, with the same participant and trial spreads):
//   slider: the impression mapped onto the slider's range, snapped to its step;
//   paired: the level whose condition gives the larger impression on this trial (the two levels'
//     trial noises independent: P(first) = Phi((m1 - m2) / (0.9 sqrt 2)), Thurstone Case V);
//   matching: each parameter set to the target's `simulate` value plus N(0, step) noise, reached
//     by one key press of `step` every 250 ms from the start (the trajectory).
// The answer for any method from this observer (rt included).
Answer simulated_answer(const Protocol& protocol, const Trial& trial, uint64_t seed);

}  // namespace lucent::experiment
