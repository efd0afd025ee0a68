// Study protocols (TOML in protocols/): any factors and levels (declared, or read from a
// PsychoPy-style conditions CSV), the parts that run in order, blocking and Latin-square
// counterbalancing by any factor, repetitions, the response method (a rating scale, a continuous
// slider, a paired comparison, a method-of-adjustment match), the participant information asked
// for, breaks and instructions.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/hash.h"
#include "core/result.h"

namespace lucent::experiment {

struct ScaleLevel {
  int value = 0;
  std::string label;      // may be empty between the anchors
  std::string reference;  // the reference sample shown in training, if any
};

// One combination of every factor's level. The levels are the truth; geometry, texture, lighting,
// area and view are the presentation roles (the booth, the printed sample, the stimulus set's
// render), filled from the factors of those names and empty where the protocol has none.
// A Condition built from the five roles alone (as the 2023 protocol's code did) means those five
// factors in that order.
struct Condition {
  Condition() = default;
  Condition(std::string g, std::string t, std::string l, std::string a, std::string v)
      : geometry(std::move(g)), texture(std::move(t)), lighting(std::move(l)), area(std::move(a)), view(std::move(v)) {}
  std::string geometry, texture, lighting, area, view;
  std::vector<std::pair<std::string, std::string>> levels;  // every factor, in the protocol's order

  // Every factor and its level (the five roles when `levels` is empty).
  std::vector<std::pair<std::string, std::string>> all() const;
  // The level of `factor`, or "" where the condition has no such factor.
  std::string level(const std::string& factor) const;
  // "geometry=bunny;texture=none;...": the stored key (names never hold ';' or '=').
  std::string key() const;
  static Condition from_key(const std::string& key);
  // Sets one factor's level (adding it at the end when new), keeping the roles in step.
  void set(const std::string& factor, const std::string& level);
  std::string describe() const;  // "bunny / texture1 / top / local / fixed"
  bool operator==(const Condition& o) const { return all() == o.all(); }
};

struct Factor {
  std::string name;
  std::vector<std::string> levels;
};

// One part of the session: its conditions (generation order), run before the next part's.
struct ConditionGroup {
  std::vector<Condition> conditions;
  int repetitions = 1;
  // The 2023 design's view of a part (the levels of lighting, area and view it holds), for the
  // paper's tables; empty where the protocol has no such factor.
  std::string view;
  std::vector<std::string> lightings, areas;
};

enum class Method { Rating, Slider, Paired, Matching };
const char* method_name(Method m);

struct SliderSpec {
  double min = 0, max = 100, start = 50, step = 1;  // step: one arrow key press
  std::string min_label, max_label;
};

// Paired comparison: every trial shows two levels of `factor` (every unordered pair of its
// levels, the other factors fixed by the condition); the first shown (left, or first in
// sequence) is counterbalanced over repetitions.
struct PairedSpec {
  std::string factor;
  std::string question = "Which looks more translucent?";
  bool sequential = false;  // one after the other instead of side by side
};

// Method of adjustment: the participant changes the live shader's parameters until the stimulus
// matches the target of the trial's `target_factor` level.
struct MatchParameter {
  std::string name;  // rho_d, rho_s, alpha (the keys of lucent view: Q/A, W/S, E/D)
  double min = 0, max = 1, start = 0.5, step = 0.05;
};
struct MatchTarget {
  std::string image;                    // a target image (relative to the protocol), or
  std::string sample;                   // a physical sample's name
  std::map<std::string, double> simulate;  // where the simulated observer converges (--simulate)
};
struct MatchingSpec {
  std::vector<MatchParameter> parameters;
  std::filesystem::path stimulus;  // the stimulus file adjusted on screen ("": the trial's screen file, or the default scene)
  std::string target_factor;
  std::map<std::string, MatchTarget> targets;  // by the target factor's level
};

// A field of the participant form (PsychoPy's experiment-info dialog).
struct InfoField {
  std::string name, label;
  std::string type = "text";  // text, integer, number, choice
  std::vector<std::string> options;
  double min = -1e300, max = 1e300;
  bool required = true;
  std::string where;  // "file:line: participant_info.NAME", for messages
};

// The screen's geometry and response, for stimuli of a stated size.
struct DisplayProfile {
  bool set = false;
  double width_cm = 0, distance_cm = 0;
  int width_px = 0;  // the screen's width in pixels (0: the window's)
  double gamma = 2.2;
  std::vector<double> lut;      // measured: luminance (0..1) at equally spaced input levels
  double stimulus_deg = 0;      // the stimulus's width in degrees of visual angle; 0: 1:1 pixels
  std::string source;           // where it was read, for messages
  // Pixels that subtend `deg` degrees at the viewing distance.
  double pixels_for_degrees(double deg, int screen_width_px) const;
};

struct Protocol {
  std::string name, version;
  std::string instructions;
  std::string definition;         // what the scale measures, shown with the training's references
  std::vector<ScaleLevel> scale;  // ascending values (rating method)
  std::vector<Factor> factors;    // every factor, in order (stimulus factors first)
  std::vector<std::string> geometries, textures;
  std::vector<std::string> lightings, areas, views;  // the role factors' levels (empty when absent)
  std::vector<ConditionGroup> parts;                 // run in this order (part 1, part 2, ...)
  std::optional<std::filesystem::path> conditions_file;  // the conditions CSV, when one was read
  std::string conditions_csv;                            // its text (stored with the protocol)
  std::string block_by;        // the factor whose levels form blocks ("" : one block per part)
  bool counterbalance = true;  // block order by a balanced Latin square row
  int repetitions = 1;
  bool shuffle_within_block = true;
  int break_every = 0;  // trials between breaks; 0: none
  Method method = Method::Rating;
  SliderSpec slider;
  PairedSpec paired;
  MatchingSpec matching;
  std::vector<InfoField> participant_info;
  DisplayProfile display;
  // On-screen presentation: a stimulus file per "geometry/texture" (relative to the protocol),
  // or a built stimulus set (`stimuli.set`, a folder made by `lucent stimuli build`) whose
  // renders GEOMETRY/renders/TEXTURE_LIGHTING_AREA.png are shown as they are.
  std::map<std::string, std::filesystem::path> screen_files;
  std::optional<std::filesystem::path> screen_set;

  std::string text;  // the file as read, stored with every session
  std::string hash;  // SHA-256 of the text (hex, as sha256sum prints it): a session names the protocol it ran

  int min_rating() const { return scale.empty() ? 0 : scale.front().value; }
  int max_rating() const { return scale.empty() ? 0 : scale.back().value; }
  bool valid_rating(int r) const;
  size_t trials_per_participant() const;
  const Factor* factor(const std::string& name) const;
  // The 2023 paper's design (its five factors and a rating scale): its Tables 1-4 apply.
  bool paper_design() const;
  // Balanced Latin square rows of the parts' block orders (1 when nothing is counterbalanced).
  int latin_rows() const;
};

// The pre-rendered image of a condition in the protocol's stimulus set (screen_set must be set).
std::filesystem::path screen_set_image(const Protocol& p, const std::string& geometry, const std::string& texture,
                                       const std::string& lighting, const std::string& area);
// Refuses a stimulus set that lacks a render some trial of the protocol needs, naming it.
Status check_screen_set(const Protocol& p);

// The most trials a protocol may give one participant.
inline constexpr size_t kMaxTrials = 100000;

Result<Protocol> load_protocol(const std::filesystem::path& path);
// The same from text (`source` names it in messages); `conditions_csv`, when given, is the
// conditions file's text (a stored protocol's), read instead of the file.
Result<Protocol> parse_protocol(const std::string& text, const std::string& source,
                                const std::filesystem::path& base_dir = {},
                                const std::optional<std::string>& conditions_csv = std::nullopt);

// Participant information given as "key=value" (--info), checked against the protocol's fields:
// an unknown key, a value off its type or options, or a required field left empty is refused.
Result<std::map<std::string, std::string>> check_participant_info(const Protocol& p,
                                                                  const std::map<std::string, std::string>& given);

}  // namespace lucent::experiment
