#include "experiment/session.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace lucent::experiment {

const char* stage_name(Stage s) {
  switch (s) {
    case Stage::Welcome: return "welcome";
    case Stage::Instructions: return "instructions";
    case Stage::Training: return "training";
    case Stage::Trial: return "trial";
    case Stage::Break: return "break";
    case Stage::Paused: return "paused";
    case Stage::Finished: return "finished";
    case Stage::Aborted: return "aborted";
  }
  return "?";
}

SessionRunner::SessionRunner(const Protocol& protocol, Store& store, SessionRecord record, Presentation mode)
    : protocol_(protocol), store_(store), record_(std::move(record)), mode_(mode) {}

const Trial* SessionRunner::current() const {
  return stage_ == Stage::Trial && trial_ >= 0 ? &record_.schedule.trials[size_t(trial_)] : nullptr;
}

const Trial* SessionRunner::upcoming() const {
  if (const Trial* t = current()) return t;
  const int next = record_.next_trial();
  return next >= 0 ? &record_.schedule.trials[size_t(next)] : nullptr;
}

Status SessionRunner::enter_trial_or_finish() {
  const int next = record_.next_trial();
  if (next < 0) {
    if (Status s = store_.set_status(record_.id, "finished"); !s) return s;
    stage_ = Stage::Finished;
    trial_ = -1;
    return {};
  }
  stage_ = Stage::Trial;
  trial_ = next;
  shown_at_ = utc_now();
  shown_clock_ = std::chrono::steady_clock::now();
  return {};
}

Status SessionRunner::next() {
  switch (stage_) {
    case Stage::Welcome: stage_ = Stage::Instructions; return {};
    case Stage::Instructions: stage_ = Stage::Training; return {};
    case Stage::Training:
    case Stage::Break: since_break_ = 0; return enter_trial_or_finish();
    default: return Error::runtime(std::string("session: cannot go on from the ") + stage_name(stage_) + " screen");
  }
}

Status SessionRunner::rate(int rating, double rt_ms) {
  if (stage_ != Stage::Trial || trial_ < 0)
    return Error::runtime(std::string("session: a rating arrived on the ") + stage_name(stage_) + " screen");
  if (!protocol_.valid_rating(rating))
    return Error::bad_input("rating " + std::to_string(rating) + " is not on the scale (" +
                            std::to_string(protocol_.min_rating()) + " to " + std::to_string(protocol_.max_rating()) + ")");
  Response r;
  r.session_id = record_.id;
  r.trial_index = trial_;
  r.rating = rating;
  r.rt_ms = rt_ms >= 0 ? rt_ms
                       : std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - shown_clock_).count();
  r.shown_at = shown_at_;
  // Committed before anything else is shown: if this fails, the trial stays on screen.
  if (Status s = store_.record(r); !s) return s;
  record_.answered.insert(trial_);
  ++since_break_;
  if (protocol_.break_every > 0 && since_break_ >= protocol_.break_every && record_.next_trial() >= 0) {
    stage_ = Stage::Break;
    trial_ = -1;
    return {};
  }
  return enter_trial_or_finish();
}

void SessionRunner::pause() {
  if (stage_ == Stage::Paused || stage_ == Stage::Finished || stage_ == Stage::Aborted) return;
  before_pause_ = stage_;
  stage_ = Stage::Paused;
}

void SessionRunner::resume() {
  if (stage_ != Stage::Paused) return;
  stage_ = before_pause_;
  if (stage_ == Stage::Trial) shown_clock_ = std::chrono::steady_clock::now();  // a pause is not thinking time
}

Status SessionRunner::abort() {
  if (stage_ == Stage::Finished) return {};
  stage_ = Stage::Aborted;
  trial_ = -1;
  return store_.set_status(record_.id, "aborted");
}

Screen SessionRunner::screen() const {
  Screen s;
  s.stage = stage_;
  const std::string progress = std::to_string(answered()) + " of " + std::to_string(total()) + " answered";
  switch (stage_) {
    case Stage::Welcome:
      s.title = protocol_.name + " " + protocol_.version;
      s.participant_text = "Welcome. Thank you for taking part.";
      s.experimenter_text = "Participant " + record_.participant + ", session " + std::to_string(record_.number) +
                            (answered() ? " (resumed: " + progress + ")" : "");
      s.keys = {"Enter: continue", "Esc: abort"};
      break;
    case Stage::Instructions:
      s.title = "Instructions";
      s.participant_text = protocol_.instructions;
      s.keys = {"Enter: continue"};
      break;
    case Stage::Training: {
      s.title = "The rating scale";
      std::string t;
      for (const ScaleLevel& l : protocol_.scale) {
        t += std::to_string(l.value) + (l.label.empty() ? "" : " = " + l.label);
        if (!l.reference.empty()) t += "   (reference sample: " + l.reference + ")";
        t += "\n";
      }
      s.participant_text = t;
      s.experimenter_text = "Show the reference samples, then continue.";
      s.keys = {"Enter: start the trials"};
      break;
    }
    case Stage::Trial: {
      const Trial& t = *current();
      const Condition& c = t.condition;
      s.title = "Trial " + std::to_string(answered() + 1) + " of " + std::to_string(total());
      s.participant_text = "How translucent does it look? " + std::to_string(protocol_.min_rating()) + " (" +
                           protocol_.scale.front().label + ") to " + std::to_string(protocol_.max_rating()) + " (" +
                           protocol_.scale.back().label + ")" +
                           (c.area == "local" ? "\nLook at the marked local area." : "\nLook at the whole object.");
      s.experimenter_text = mode_ == Presentation::Physical
                                ? "Place sample " + c.geometry + "_" + c.texture + " under " + c.lighting +
                                      " lighting; observation: " + c.area + ", view " + c.view +
                                      (c.view == "dynamic" ? " (hand it to the participant)" : "")
                                : "On screen: " + c.geometry + "_" + c.texture + ", " + c.lighting + ", " + c.area;
      s.keys = {std::to_string(protocol_.min_rating()) + "-" + std::to_string(protocol_.max_rating()) + ": rate",
                "Space: pause", "Esc: abort (answers so far are kept)"};
      break;
    }
    case Stage::Break:
      s.title = "Break";
      s.participant_text = "Take a short rest. " + progress + ".";
      s.keys = {"Enter: continue"};
      break;
    case Stage::Paused:
      s.title = "Paused";
      s.participant_text = "The session is paused.";
      s.keys = {"Space: resume", "Esc: abort (answers so far are kept)"};
      break;
    case Stage::Finished:
      s.title = "Thank you";
      s.participant_text = "The session is complete.";
      s.experimenter_text = progress;
      s.keys = {"Esc: close"};
      break;
    case Stage::Aborted:
      s.title = "Aborted";
      s.participant_text = "The session was stopped; " + progress + " and stored. Run it again to resume.";
      s.keys = {"Esc: close"};
      break;
  }
  return s;
}

int simulated_rating(const Protocol& p, const Trial& trial, uint64_t seed) {
  static const std::map<std::string, double> effect = {
      {"texture1", 0.9}, {"texture2", 0.6}, {"back", 1.0}, {"front", -0.3}, {"diffused", 0.2},
      {"local", 0.4},    {"dragon", 0.5},   {"buddha", 0.3}, {"armadillo", -0.2}, {"dynamic", -0.3}};
  auto e = [&](const std::string& level) {
    auto it = effect.find(level);
    return it == effect.end() ? 0.0 : it->second;
  };
  const Condition& c = trial.condition;
  const double mid = 0.5 * (p.min_rating() + p.max_rating()) - 1.0;
  const double mu = mid + e(c.geometry) + e(c.texture) + e(c.lighting) + e(c.area) + e(c.view);
  SplitMix64 rng{seed ^ (kGoldenGamma * uint64_t(trial.index + 1))};
  const int r = int(std::lround(mu + 0.7 * rng.normal()));
  // Snap to the nearest value on the scale.
  int best = p.scale.front().value;
  for (const ScaleLevel& l : p.scale)
    if (std::abs(l.value - r) < std::abs(best - r)) best = l.value;
  return best;
}

}  // namespace lucent::experiment
