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
    if (log_) log_->event("finished", std::to_string(answered()) + " of " + std::to_string(total()) + " answered");
    return {};
  }
  stage_ = Stage::Trial;
  trial_ = next;
  shown_at_ = utc_now();
  shown_clock_ = std::chrono::steady_clock::now();
  if (log_) log_->event("trial", std::to_string(next) + " " + record_.schedule.trials[size_t(next)].condition.describe());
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
  Answer a;
  a.rating = rating;
  a.rt_ms = rt_ms;
  return respond(a);
}

void SessionRunner::mark_onset() {
  if (stage_ != Stage::Trial) return;
  shown_at_ = utc_now();
  shown_clock_ = std::chrono::steady_clock::now();
  if (log_) log_->event("onset", "trial " + std::to_string(trial_));
}

Status SessionRunner::respond(const Answer& a) {
  if (stage_ != Stage::Trial || trial_ < 0)
    return Error::runtime(std::string("session: an answer arrived on the ") + stage_name(stage_) + " screen");
  const Trial& trial = record_.schedule.trials[size_t(trial_)];
  Response r;
  r.session_id = record_.id;
  r.trial_index = trial_;
  switch (protocol_.method) {
    case Method::Rating:
      if (!a.rating) return Error::bad_input("the rating scale needs a rating");
      if (!protocol_.valid_rating(*a.rating))
        return Error::bad_input("rating " + std::to_string(*a.rating) + " is not on the scale (" +
                                std::to_string(protocol_.min_rating()) + " to " + std::to_string(protocol_.max_rating()) + ")");
      r.rating = a.rating;
      break;
    case Method::Slider:
      if (!a.value || !std::isfinite(*a.value) || *a.value < protocol_.slider.min || *a.value > protocol_.slider.max)
        return Error::bad_input("the slider's value must lie from " + std::to_string(protocol_.slider.min) + " to " +
                                std::to_string(protocol_.slider.max));
      r.value = a.value;
      break;
    case Method::Paired:
      if (a.choice != trial.first && a.choice != trial.second)
        return Error::bad_input("the choice '" + a.choice + "' is neither of the trial's " + trial.first + " and " + trial.second);
      r.choice = a.choice;
      r.value = a.choice == trial.first ? 0.0 : 1.0;  // 0: the first shown (left), 1: the second
      break;
    case Method::Matching: {
      if (a.parameters.size() != protocol_.matching.parameters.size())
        return Error::bad_input("a match gives every adjusted parameter");
      for (size_t i = 0; i < a.parameters.size(); ++i) {
        const MatchParameter& m = protocol_.matching.parameters[i];
        if (a.parameters[i].first != m.name || !std::isfinite(a.parameters[i].second) || a.parameters[i].second < m.min - 1e-9 ||
            a.parameters[i].second > m.max + 1e-9)
          return Error::bad_input("the matched " + m.name + " must be within " + std::to_string(m.min) + " to " +
                                  std::to_string(m.max));
      }
      for (const Response::Step& st : a.trajectory)
        if (st.values.size() != a.parameters.size() || !std::isfinite(st.t_ms))
          return Error::bad_input("each adjustment step gives every parameter");
      r.parameters = a.parameters;
      r.trajectory = a.trajectory;
      r.value = a.parameters.front().second;
      break;
    }
  }
  r.rt_ms = a.rt_ms >= 0 ? a.rt_ms
                         : std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - shown_clock_).count();
  r.shown_at = shown_at_;
  r.answered_at = utc_now();
  // Committed before anything else is shown: if this fails, the trial stays on screen.
  if (Status s = store_.record(r); !s) {
    if (log_) log_->event("error", s.error().message);
    return s;
  }
  if (log_) log_->response(trial, r);
  record_.answered.insert(trial_);
  ++since_break_;
  if (protocol_.break_every > 0 && since_break_ >= protocol_.break_every && record_.next_trial() >= 0) {
    stage_ = Stage::Break;
    trial_ = -1;
    if (log_) log_->event("break", std::to_string(answered()) + " answered");
    return {};
  }
  return enter_trial_or_finish();
}

void SessionRunner::pause() {
  if (stage_ == Stage::Paused || stage_ == Stage::Finished || stage_ == Stage::Aborted) return;
  before_pause_ = stage_;
  stage_ = Stage::Paused;
  if (log_) log_->event("pause", stage_name(before_pause_));
}

void SessionRunner::resume() {
  if (stage_ != Stage::Paused) return;
  stage_ = before_pause_;
  if (stage_ == Stage::Trial) shown_clock_ = std::chrono::steady_clock::now();  // a pause is not thinking time
  if (log_) log_->event("resume", stage_name(stage_));
}

Status SessionRunner::abort() {
  if (stage_ == Stage::Finished) return {};
  stage_ = Stage::Aborted;
  trial_ = -1;
  if (log_) log_->event("abort", std::to_string(answered()) + " of " + std::to_string(total()) + " answered");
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
      if (protocol_.method != Method::Rating) {
        s.title = "Before the trials";
        s.participant_text = protocol_.definition.empty() ? protocol_.instructions : protocol_.definition;
        s.experimenter_text = "Answer any questions, then continue.";
        s.keys = {"Enter: start the trials"};
        break;
      }
      s.title = "The rating scale";
      std::string t = protocol_.definition.empty() ? "" : protocol_.definition + "\n";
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
      const std::string look = c.area == "local" ? "\nLook at the marked local area." : c.area.empty() ? "" : "\nLook at the whole object.";
      switch (protocol_.method) {
        case Method::Rating:
          s.participant_text = "How translucent does it look? " + std::to_string(protocol_.min_rating()) + " (" +
                               protocol_.scale.front().label + ") to " + std::to_string(protocol_.max_rating()) + " (" +
                               protocol_.scale.back().label + ")" + look;
          s.keys = {std::to_string(protocol_.min_rating()) + "-" + std::to_string(protocol_.max_rating()) + ": rate"};
          break;
        case Method::Slider:
          s.participant_text = "How translucent does it look? Set the slider from " +
                               (protocol_.slider.min_label.empty() ? std::string("the least") : protocol_.slider.min_label) +
                               " to " + (protocol_.slider.max_label.empty() ? std::string("the most") : protocol_.slider.max_label) + "." + look;
          s.keys = {"Left/Right or the mouse: move the slider", "Enter: confirm"};
          break;
        case Method::Paired:
          s.participant_text = protocol_.paired.question + look;
          s.keys = {protocol_.paired.sequential ? "1: the first, 2: the second" : "Left arrow: the left one, Right arrow: the right one"};
          break;
        case Method::Matching:
          s.participant_text = "Change the stimulus until it looks like the target." + look;
          s.keys = {"Q/A, W/S, E/D: adjust", "Enter: it matches"};
          break;
      }
      s.keys.push_back("Space: pause");
      s.keys.push_back("Esc: abort (answers so far are kept)");
      const std::string shown = t.first.empty() ? "" : " (" + protocol_.paired.factor + ": " + t.first + " first/left, " + t.second + " second/right)";
      if (mode_ == Presentation::Physical && !c.geometry.empty() && !c.texture.empty())
        s.experimenter_text = "Place sample " + c.geometry + "_" + c.texture + (c.lighting.empty() ? "" : " under " + c.lighting + " lighting") +
                              (c.area.empty() ? "" : "; observation: " + c.area) + (c.view.empty() ? "" : ", view " + c.view) +
                              (c.view == "dynamic" ? " (hand it to the participant)" : "") + shown;
      else
        s.experimenter_text = (mode_ == Presentation::Physical ? "Condition: " : "On screen: ") + c.describe() + shown;
      if (protocol_.method == Method::Matching) {
        const auto it = protocol_.matching.targets.find(c.level(protocol_.matching.target_factor));
        if (it != protocol_.matching.targets.end() && !it->second.sample.empty())
          s.experimenter_text += "; target: physical sample " + it->second.sample;
      }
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

namespace {

// Table 1 of the printing paper: the mean ratings (0..6) of its 10 participants in fixed view, rows
// geometry x texture (none, texture 1, texture 2), columns lighting x area.
constexpr const char* kPaperGeometries[4] = {"dragon", "bunny", "buddha", "armadillo"};
constexpr const char* kPaperTextures[3] = {"none", "texture1", "texture2"};
constexpr const char* kPaperLightings[4] = {"diffused", "top", "front", "back"};
constexpr double kTable1[12][8] = {
    // diffused whole, local; top whole, local; front whole, local; back whole, local
    {0.6, 1.4, 1.6, 0.3, 0.8, 1.9, 2.0, 1.6}, {0.5, 1.6, 2.4, 1.6, 2.1, 2.1, 0.4, 1.3}, {0.7, 0.7, 1.0, 0.6, 1.2, 0.7, 1.5, 1.3},
    {0.8, 1.2, 2.0, 0.7, 1.1, 1.9, 1.9, 1.5}, {1.5, 1.2, 2.3, 2.0, 2.0, 0.9, 1.1, 1.7}, {1.5, 1.8, 0.4, 1.9, 0.7, 1.6, 2.0, 0.6},
    {1.6, 1.6, 0.6, 1.6, 0.7, 1.4, 2.1, 0.4}, {0.6, 2.3, 1.4, 0.6, 0.5, 1.8, 2.5, 1.6}, {0.4, 1.8, 2.5, 1.8, 2.7, 2.3, 0.7, 2.1},
    {1.2, 1.5, 0.9, 1.4, 0.9, 1.3, 1.3, 0.6}, {2.5, 2.3, 0.4, 1.8, 0.5, 2.3, 1.6, 0.7}, {1.1, 2.0, 2.6, 1.4, 2.3, 2.3, 0.3, 1.7}};
// Table 4: dynamic view (diffused light), per geometry, the mean over areas and textures.
constexpr double kTable4Dynamic[4] = {1.23, 1.13, 1.37, 1.25};
// The spread of one rating about its cell's mean, on the 0..6 scale: a participant's own bias
// (the same over a session) and the trial's noise. The paper gives no spreads; these are typical
// of 7-level ratings (a rating's SD about its cell mean near 1).
constexpr double kParticipantSd = 0.5, kTrialSd = 0.9;

int index_of(const char* const* names, int n, const std::string& s) {
  for (int i = 0; i < n; ++i)
    if (s == names[i]) return i;
  return -1;
}

// The expected rating for a latent mean mu: E[snap(mu + sd z)] over z ~ N(0, 1), snapping to the
// nearest of the ascending `values`: values[0] + sum_j (v_j - v_{j-1}) P(X >= (v_{j-1} + v_j) / 2).
double expected_snapped(double mu, double sd, const std::vector<double>& values) {
  double e = values.front();
  for (size_t j = 1; j < values.size(); ++j) {
    const double cut = 0.5 * (values[j - 1] + values[j]);
    e += (values[j] - values[j - 1]) * 0.5 * std::erfc((cut - mu) / (sd * std::sqrt(2.0)));
  }
  return e;
}

// The additive model for conditions the paper did not run (other geometries or levels).
double additive_mean(const Condition& c) {
  static const std::map<std::string, double> effect = {
      {"texture1", 0.24}, {"texture2", 0.18}, {"back", 0.0}, {"front", 0.1}, {"top", 0.0}, {"diffused", -0.05},
      {"local", 0.1},     {"dragon", -0.15}, {"buddha", 0.08}, {"armadillo", 0.05}, {"dynamic", -0.1}};
  auto e = [&](const std::string& level) {
    auto it = effect.find(level);
    return it == effect.end() ? 0.0 : it->second;
  };
  return 1.26 + e(c.geometry) + e(c.texture) + e(c.lighting) + e(c.area) + e(c.view);
}

}  // namespace

double paper_cell_mean(const Condition& c) {
  const int g = index_of(kPaperGeometries, 4, c.geometry), t = index_of(kPaperTextures, 3, c.texture),
            l = index_of(kPaperLightings, 4, c.lighting);
  const int a = c.area == "whole" ? 0 : c.area == "local" ? 1 : -1;
  if (c.view == "dynamic" && g >= 0 && t >= 0 && a >= 0 && c.lighting == "diffused") return kTable4Dynamic[g];
  if (c.view == "fixed" && g >= 0 && t >= 0 && l >= 0 && a >= 0) return kTable1[g * 3 + t][l * 2 + a];
  return -1.0;
}

double simulated_mean(const Protocol& p, const Condition& c) {
  const double paper = paper_cell_mean(c);
  const double mean06 = paper >= 0 ? paper : additive_mean(c);
  // The paper's 0..6 mapped onto the protocol's scale, from its lowest to its highest value.
  return p.min_rating() + (p.max_rating() - p.min_rating()) * mean06 / 6.0;
}

int simulated_rating(const Protocol& p, const Trial& trial, uint64_t seed) {
  std::vector<double> values;
  for (const ScaleLevel& l : p.scale) values.push_back(l.value);
  const double unit = (p.max_rating() - p.min_rating()) / 6.0;  // one step of the paper's scale
  const double sd = std::sqrt(kParticipantSd * kParticipantSd + kTrialSd * kTrialSd) * std::max(unit, 1e-9);
  const double target = std::clamp(simulated_mean(p, trial.condition), values.front(), values.back());
  // The latent mean whose snapped ratings average to the target (the scale's ends censor them):
  // bisection, the expectation rising with mu.
  double lo = values.front() - 8 * sd, hi = values.back() + 8 * sd;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (expected_snapped(mid, sd, values) < target ? lo : hi) = mid;
  }
  const double mu = 0.5 * (lo + hi);
  SplitMix64 participant{seed ^ 0x9e3779b97f4a7c15ull};  // the same bias over the session
  SplitMix64 rng{seed ^ (kGoldenGamma * uint64_t(trial.index + 1))};
  const double x = mu + unit * (kParticipantSd * participant.normal() + kTrialSd * rng.normal());
  // Snap to the nearest value on the scale.
  int best = p.scale.front().value;
  for (const ScaleLevel& l : p.scale)
    if (std::abs(l.value - x) < std::abs(best - x)) best = l.value;
  return best;
}

namespace {

// The observer's impression of a condition on the paper's 0..6 scale.
double impression06(const Condition& c) {
  const double paper = paper_cell_mean(c);
  return paper >= 0 ? paper : additive_mean(c);
}

}  // namespace

Answer simulated_answer(const Protocol& p, const Trial& trial, uint64_t seed) {
  Answer a;
  a.rt_ms = 800.0 + 50.0 * (trial.index % 7);
  SplitMix64 participant{seed ^ 0x9e3779b97f4a7c15ull};  // the same bias over the session
  SplitMix64 rng{seed ^ (kGoldenGamma * uint64_t(trial.index + 1))};
  switch (p.method) {
    case Method::Rating:
      a.rating = simulated_rating(p, trial, seed);
      break;
    case Method::Slider: {
      const double x = std::clamp(impression06(trial.condition) + kParticipantSd * participant.normal() + kTrialSd * rng.normal(), 0.0, 6.0);
      const SliderSpec& sl = p.slider;
      const double v = sl.min + (sl.max - sl.min) * x / 6.0;
      a.value = std::clamp(sl.min + std::round((v - sl.min) / sl.step) * sl.step, sl.min, sl.max);
      break;
    }
    case Method::Paired: {
      Condition c1 = trial.condition, c2 = trial.condition;
      c1.set(p.paired.factor, trial.first);
      c2.set(p.paired.factor, trial.second);
      const double m1 = impression06(c1) + kTrialSd * rng.normal(), m2 = impression06(c2) + kTrialSd * rng.normal();
      a.choice = m1 >= m2 ? trial.first : trial.second;
      break;
    }
    case Method::Matching: {
      const auto it = p.matching.targets.find(trial.condition.level(p.matching.target_factor));
      std::vector<double> now, goal;
      for (const MatchParameter& m : p.matching.parameters) {
        double target = m.start;
        if (it != p.matching.targets.end() && it->second.simulate.count(m.name)) target = it->second.simulate.at(m.name);
        const double g = std::clamp(target + m.step * rng.normal(), m.min, m.max);
        now.push_back(m.start);
        goal.push_back(g);
        a.parameters.push_back({m.name, g});
      }
      // One key press of `step` every 250 ms towards the goal, one parameter after another; the
      // last press lands on the goal.
      double t = 0;
      a.trajectory.push_back({t, now});
      for (size_t k = 0; k < now.size(); ++k) {
        const double step = p.matching.parameters[k].step;
        while (std::abs(goal[k] - now[k]) > 1e-12) {
          const double d = goal[k] - now[k];
          now[k] = std::abs(d) <= step ? goal[k] : now[k] + (d > 0 ? step : -step);
          t += 250.0;
          a.trajectory.push_back({t, now});
        }
      }
      a.rt_ms = t + 600.0;
      break;
    }
  }
  return a;
}

}  // namespace lucent::experiment
