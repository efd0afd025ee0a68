// The session window under Xvfb, typed into by xdotool as a participant would; the database then
// holds exactly what was typed. CTest runs this under xvfb-run.
#include <gtest/gtest.h>

#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <csignal>
#include <thread>

#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "io/image_io.h"
#include "test_support.h"

namespace lucent {
namespace {

using namespace std::chrono_literals;

const char* kFourTrials = R"(
[study]
name = "gui-test"
instructions = "Rate each one."
[scale]
values = [0, 1, 2, 3, 4, 5, 6]
labels = ["opaque", "", "", "", "", "", "transparent"]
[stimuli]
geometries = ["bunny"]
textures = ["none", "texture1"]
[factors]
lighting = ["top", "back"]
area = ["whole"]
view = ["fixed"]
[[parts]]
view = "fixed"
lighting = ["top", "back"]
area = ["whole"]
[design]
break_every = 2
)";

int sh(const std::string& c) { return std::system(c.c_str()); }

pid_t start(const std::filesystem::path& protocol, const std::string& participant, const std::filesystem::path& db,
            const char* present = "physical", std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {LUCENT_BINARY, "session", protocol.string(), "--participant", participant, "--db",
                                db.string(), "--present", present};
  a.insert(a.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (std::string& x : a) argv.push_back(x.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// A field of the session's status file (--status), waiting up to 5 s for it to read `want`.
std::string status_field(const std::filesystem::path& f, const std::string& key, const std::string& want) {
  std::string got;
  for (int i = 0; i < 50; ++i) {
    if (std::filesystem::exists(f)) {
      const nlohmann::json j = nlohmann::json::parse(test::read_file(f), nullptr, false);
      if (!j.is_discarded() && j.contains(key)) got = j[key].is_string() ? j[key].get<std::string>() : j[key].dump();
      if (got == want) return got;
    }
    std::this_thread::sleep_for(100ms);
  }
  return got;
}

int wait_exit(pid_t pid) {
  int status = -1;
  for (int i = 0; i < 150; ++i) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::this_thread::sleep_for(100ms);
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -2;
}

struct Stored {
  std::vector<int> ratings;  // in trial order
  std::string status;
};

// The rows of a query about one participant (its one parameter), each column as text.
std::vector<std::vector<std::string>> rows_of(const std::filesystem::path& db, const char* sql, const std::string& participant) {
  std::vector<std::vector<std::string>> out;
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h, sql, -1, &s, nullptr);
  sqlite3_bind_text(s, 1, participant.c_str(), -1, SQLITE_TRANSIENT);
  while (sqlite3_step(s) == SQLITE_ROW) {
    out.emplace_back();
    for (int c = 0; c < sqlite3_column_count(s); ++c)
      out.back().emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(s, c)));
  }
  sqlite3_finalize(s);
  sqlite3_close(h);
  return out;
}

Stored stored(const std::filesystem::path& db, const std::string& participant) {
  Stored out;
  for (const auto& r : rows_of(db,
                               "SELECT r.rating, s.status FROM response r JOIN session s ON s.id = r.session_id "
                               "WHERE s.participant_id = ? ORDER BY r.trial_index",
                               participant)) {
    out.ratings.push_back(std::stoi(r[0]));
    out.status = r[1];
  }
  return out;
}

void keys(const std::string& k) { ASSERT_EQ(sh("xdotool key --delay 150 " + k), 0) << k; }

// The conditions of a participant's trials, "texture_lighting", in trial order.
std::vector<std::string> trial_conditions(const std::filesystem::path& db, const std::string& participant) {
  std::vector<std::string> out;
  for (const auto& r : rows_of(db,
                               "SELECT t.texture, t.lighting FROM trial t JOIN session s ON s.id = t.session_id "
                               "WHERE s.participant_id = ? ORDER BY t.trial_index",
                               participant))
    out.push_back(r[0] + "_" + r[1]);
  return out;
}

// The window (1024 x 720) gives the stimulus its top 72 %, 1024 x 518: the panels are below it.
constexpr int kRegionW = 1024, kRegionH = 518;
Image stimulus_region(const Image& shot) {
  Image out(kRegionW, kRegionH, shot.channels);
  for (int y = 0; y < kRegionH && y < shot.height; ++y)
    for (int x = 0; x < kRegionW && x < shot.width; ++x)
      for (int c = 0; c < shot.channels; ++c) out.at(x, y, c) = shot.at(x, y, c);
  return out;
}

// Mean absolute difference over the stimulus region's middle (a 200 x 160 box) of two images of
// the region's size.
double middle_difference(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height || a.width < 400) return 1e9;
  double sum = 0;
  int n = 0;
  for (int y = a.height / 2 - 80; y < a.height / 2 + 80; ++y)
    for (int x = a.width / 2 - 100; x < a.width / 2 + 100; ++x)
      for (int c = 0; c < 3; ++c, ++n) sum += std::abs(a.at(x, y, c) - b.at(x, y, c));
  return sum / n;
}

// Each trial's screenshot against each condition's expected picture: the trial's own condition is
// within `tolerance` and closer than every other condition's.
void expect_each_trial_shows_its_condition(const std::filesystem::path& shots, const std::vector<std::string>& trials,
                                           const std::map<std::string, Image>& expected, double tolerance) {
  ASSERT_EQ(trials.size(), 4u);
  for (size_t i = 0; i < trials.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "trial-%03zu.png", i);
    Result<Image> shot = read_image(shots / name);
    ASSERT_TRUE(shot.ok()) << shot.error().message;
    const Image region = stimulus_region(*shot);
    const double own = middle_difference(region, expected.at(trials[i]));
    std::printf("%s (%s): mean difference %.4f from its condition's picture\n", name, trials[i].c_str(), own);
    EXPECT_LT(own, tolerance) << name << " against " << trials[i];
    for (const auto& [condition, image] : expected) {
      if (condition != trials[i]) {
        EXPECT_LT(own, middle_difference(region, image)) << name << " looks like " << condition;
      }
    }
  }
}

TEST(SessionGui, TypedRatingsAreStoredBreaksAndPausesWork) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  test::write_file(dir / "p.toml", kFourTrials);
  const pid_t pid = start(dir / "p.toml", "g1", dir / "s.db");
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return");  // welcome, instructions, the scale
  keys("1 2");                   // two trials, then the break
  keys("Return");                // end the break
  keys("3 space 5 space 4");     // a pause swallows the 5
  std::this_thread::sleep_for(800ms);
  keys("Escape");                // finished: Esc closes
  EXPECT_EQ(wait_exit(pid), 0);
  const Stored s = stored(dir / "s.db", "g1");
  EXPECT_EQ(s.ratings, (std::vector<int>{1, 2, 3, 4}));
  EXPECT_EQ(s.status, "finished");
}

// The app's experimenter view drives a participant-only window: the status file follows the
// session, SIGUSR1 pauses and resumes, SIGTERM stops it with the answers kept.
TEST(SessionGui, StatusFileAndSignalsLetTheExperimenterPauseAndStop) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  test::write_file(dir / "p.toml", kFourTrials);
  const std::filesystem::path st = dir / "status.json";
  const pid_t pid = start(dir / "p.toml", "g5", dir / "s.db", "physical", {"--status", st.string(), "--participant-only"});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(status_field(st, "total", "4"), "4");
  keys("Return Return Return 1");
  EXPECT_EQ(status_field(st, "answered", "1"), "1");
  EXPECT_EQ(status_field(st, "stage", "trial"), "trial");
  kill(pid, SIGUSR1);
  EXPECT_EQ(status_field(st, "stage", "paused"), "paused");
  keys("5");  // paused: not a rating
  kill(pid, SIGUSR1);
  EXPECT_EQ(status_field(st, "stage", "trial"), "trial");
  keys("2");
  EXPECT_EQ(status_field(st, "answered", "2"), "2");
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 0);
  EXPECT_EQ(status_field(st, "stage", "aborted"), "aborted");
  const Stored s = stored(dir / "s.db", "g5");
  EXPECT_EQ(s.ratings, (std::vector<int>{1, 2}));
  EXPECT_EQ(s.status, "aborted");
}

TEST(SessionGui, ClosingDuringASessionAsksAndKeepsTheAnswers) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  test::write_file(dir / "p.toml", kFourTrials);
  const pid_t pid = start(dir / "p.toml", "g2", dir / "s.db");
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return 6");
  keys("Escape n");  // asked; no: go on
  keys("0");
  keys("Escape y");  // asked; yes: stop, keeping the two answers
  EXPECT_EQ(wait_exit(pid), 0);
  Stored s = stored(dir / "s.db", "g2");
  EXPECT_EQ(s.ratings, (std::vector<int>{6, 0}));
  EXPECT_EQ(s.status, "aborted");

  // Running the participant again resumes at trial 3.
  const pid_t again = start(dir / "p.toml", "g2", dir / "s.db");
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return 2 Return 3");
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(again), 0);
  s = stored(dir / "s.db", "g2");
  EXPECT_EQ(s.ratings, (std::vector<int>{6, 0, 2, 3}));
  EXPECT_EQ(s.status, "finished");
}

TEST(SessionGui, OnScreenTrialsRenderTheStimulus) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  // Each geometry/texture names a stimulus file: here the shipped examples (the default scene,
  // opaque and reversed), lit by each trial's booth.
  const std::string ex = std::string(LUCENT_SOURCE_DIR) + "/stimuli/examples/";
  const std::map<std::string, std::string> file = {{"none", ex + "default-opaque-diffused.toml"},
                                                   {"texture1", ex + "default-reversed-back.toml"}};
  test::write_file(dir / "p.toml", std::string(kFourTrials) + "[stimuli.screen]\nbunny.none = \"" + file.at("none") +
                                       "\"\nbunny.texture1 = \"" + file.at("texture1") + "\"\n");
  const pid_t pid = start(dir / "p.toml", "s1", dir / "s.db", "screen", {"--screenshot-dir", (dir / "shots").string()});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return 4 5 Return 6");  // every trial draws its stimulus file, loaded at start
  keys("2");
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  const Stored s = stored(dir / "s.db", "s1");
  EXPECT_EQ(s.ratings, (std::vector<int>{4, 5, 6, 2}));
  EXPECT_EQ(s.status, "finished");
  // What each trial showed is the offscreen render of its stimulus under its booth, at the
  // stimulus region's size (1024 x 518 of the 1024 x 720 window): 8-bit rounding and the two GL
  // paths' blending of the object's edge stay under 2 % on average.
  std::map<std::string, Image> expected;
  for (const char* texture : {"none", "texture1"})
    for (const char* lighting : {"top", "back"}) {
      const std::string key = std::string(texture) + "_" + lighting;
      const std::filesystem::path out = dir / (key + ".png");
      ASSERT_EQ(test::run_command(std::string("'") + LUCENT_BINARY + "' render '" + file.at(texture) + "' --lighting " +
                                  lighting + " --width 1024 --height 518 --out '" + out.string() + "'").code, 0);
      Result<Image> img = read_image(out);
      ASSERT_TRUE(img.ok());
      expected[key] = std::move(img).value();
    }
  expect_each_trial_shows_its_condition(dir / "shots", trial_conditions(dir / "s.db", "s1"), expected, 0.02);

  // A protocol without stimulus files refuses on-screen mode before the first trial.
  test::write_file(dir / "none.toml", kFourTrials);
  test::ProcessRun r = test::run_command(std::string("'") + LUCENT_BINARY + "' session '" + (dir / "none.toml").string() +
                                         "' --participant s2 --db '" + (dir / "t.db").string() + "' --present screen");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("needs stimuli.screen.bunny.none"), std::string::npos) << r.output;
}

TEST(SessionGui, OnScreenTrialsShowTheRendersOfABuiltStimulusSet) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  // A stimulus set's layout (GEOMETRY/renders/TEXTURE_LIGHTING_AREA.png), each condition's render
  // a colour of its own, so that a screenshot tells which one is on screen.
  const std::filesystem::path renders = dir / "set" / "bunny" / "renders";
  std::filesystem::create_directories(renders);
  const std::map<std::string, glm::vec3> colour = {{"none_top", {0.8f, 0.1f, 0.1f}},
                                                   {"none_back", {0.1f, 0.7f, 0.2f}},
                                                   {"texture1_top", {0.15f, 0.2f, 0.9f}},
                                                   {"texture1_back", {0.9f, 0.8f, 0.1f}}};
  std::map<std::string, Image> expected;
  for (const auto& [key, c] : colour) {
    Image img(96, 72, 3);
    for (int y = 0; y < 72; ++y)
      for (int x = 0; x < 96; ++x)
        for (int k = 0; k < 3; ++k) img.at(x, y, k) = c[k];
    ASSERT_TRUE(write_image(renders / (key + "_whole.png"), img).ok());
    Image window(kRegionW, kRegionH, 3);  // what the stimulus region's middle shows: the render, fitted
    for (int y = 0; y < kRegionH; ++y)
      for (int x = 0; x < kRegionW; ++x)
        for (int k = 0; k < 3; ++k) window.at(x, y, k) = std::round(c[k] * 255.0f) / 255.0f;
    expected[key] = std::move(window);
  }
  std::string protocol = kFourTrials;
  const std::string line = "textures = [\"none\", \"texture1\"]";
  protocol.replace(protocol.find(line), line.size(), line + "\nset = \"set\"");
  test::write_file(dir / "p.toml", protocol);
  const pid_t pid = start(dir / "p.toml", "s1", dir / "s.db", "screen", {"--screenshot-dir", (dir / "shots").string()});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return 1 2 Return 3");
  keys("0");
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  const Stored s = stored(dir / "s.db", "s1");
  EXPECT_EQ(s.ratings, (std::vector<int>{1, 2, 3, 0}));
  EXPECT_EQ(s.status, "finished");
  expect_each_trial_shows_its_condition(dir / "shots", trial_conditions(dir / "s.db", "s1"), expected, 1.5 / 255);
  // A set that lacks a render some trial needs is refused before the first trial, naming it.
  std::filesystem::remove(renders / "texture1_back_whole.png");
  test::ProcessRun r = test::run_command(std::string("'") + LUCENT_BINARY + "' session '" + (dir / "p.toml").string() +
                                         "' --participant s3 --db '" + (dir / "t.db").string() + "' --present screen");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("lacks 1 render(s)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("texture1_back_whole.png"), std::string::npos) << r.output;
}

// A solid-coloured render for a stimulus set's layout.
void solid_png(const std::filesystem::path& f, glm::vec3 c, int w = 96, int h = 72) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < 3; ++k) img.at(x, y, k) = c[k];
  ASSERT_TRUE(write_image(f, img).ok());
}

// The mean colour of a box of a screenshot.
glm::vec3 mean_colour(const Image& img, int x0, int y0, int w, int h) {
  glm::vec3 sum(0.0f);
  for (int y = y0; y < y0 + h; ++y)
    for (int x = x0; x < x0 + w; ++x) sum += glm::vec3(img.at(x, y, 0), img.at(x, y, 1), img.at(x, y, 2));
  return sum / float(w * h);
}

TEST(SessionGui, TheParticipantFormIsAskedFirstThenASliderIsSetByKeys) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  test::write_file(dir / "p.toml", R"([study]
name = "slider-gui"
[factors]
medium = ["wax", "milk"]
[response]
method = "slider"
min = 0
max = 10
start = 5
step = 1
labels = ["opaque", "transparent"]
[participant_info]
age = { label = "Age", type = "integer", min = 18, max = 99 }
vision = { label = "Vision", type = "choice", options = ["normal", "corrected"] }
[design]
shuffle_within_block = false
)");
  const pid_t pid = start(dir / "p.toml", "f1", dir / "s.db");
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(800ms);
  keys("Return");  // an empty form is refused: the session stays on its first screen
  ASSERT_EQ(sh("xdotool type --delay 120 17"), 0);  // under the minimum age, refused too
  keys("Return");
  keys("BackSpace BackSpace");
  ASSERT_EQ(sh("xdotool type --delay 120 34"), 0);
  keys("Tab");
  ASSERT_EQ(sh("xdotool type --delay 120 normal"), 0);
  keys("Return");  // stored; on to the instructions
  keys("Return Return");
  keys("Right Right Return");  // 5 + 2
  keys("Left Left Left Return");  // 5 - 3
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  const auto values = rows_of(dir / "s.db",
                              "SELECT r.value, r.rating IS NULL FROM response r JOIN session s ON s.id = r.session_id "
                              "WHERE s.participant_id = ? ORDER BY r.trial_index",
                              "f1");
  ASSERT_EQ(values.size(), 2u);
  EXPECT_EQ(std::stod(values[0][0]), 7.0);
  EXPECT_EQ(std::stod(values[1][0]), 2.0);
  EXPECT_EQ(values[0][1], "1");  // a slider has no rating
  const auto info = rows_of(dir / "s.db", "SELECT field, value FROM participant_info WHERE participant_id = ? ORDER BY field", "f1");
  ASSERT_EQ(info.size(), 2u);
  EXPECT_EQ(info[0], (std::vector<std::string>{"age", "34"}));
  EXPECT_EQ(info[1], (std::vector<std::string>{"vision", "normal"}));
  // The session's CSV beside the database, a row per trial; the event log has the refusals.
  const std::string csv = test::read_file(dir / "s-sessions" / "study-sliderGui_subject-f1_session-1_data.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);
  const std::string events = test::read_file(dir / "s-sessions" / "study-sliderGui_subject-f1_session-1_events.tsv");
  EXPECT_NE(events.find("p.toml:13: participant_info.age (Age): required, and left empty"), std::string::npos) << events;
  EXPECT_NE(events.find("17 is outside 18 to 99"), std::string::npos);
  EXPECT_NE(events.find("\tkey\tRight"), std::string::npos);
  EXPECT_NE(events.find("\tonset\t"), std::string::npos);
}

TEST(SessionGui, APairedComparisonShowsBothSideBySideInBothPositions) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  const std::filesystem::path renders = dir / "set" / "bunny" / "renders";
  std::filesystem::create_directories(renders);
  const glm::vec3 red{0.8f, 0.1f, 0.1f}, blue{0.1f, 0.2f, 0.9f};
  solid_png(renders / "none_top_whole.png", red);
  solid_png(renders / "texture1_top_whole.png", blue);
  test::write_file(dir / "p.toml", R"([study]
name = "paired-gui"
[stimuli]
geometries = ["bunny"]
textures = ["none", "texture1"]
set = "set"
[factors]
lighting = ["top"]
area = ["whole"]
[response]
method = "paired"
factor = "texture"
[design]
repetitions = 2
)");
  const pid_t pid = start(dir / "p.toml", "c1", dir / "s.db", "screen", {"--screenshot-dir", (dir / "shots").string()});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return Left Right");  // the left one, then the right one
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  const auto rows = rows_of(dir / "s.db",
                            "SELECT t.first_level, t.second_level, r.choice FROM response r JOIN trial t ON t.session_id = "
                            "r.session_id AND t.trial_index = r.trial_index JOIN session s ON s.id = r.session_id WHERE "
                            "s.participant_id = ? ORDER BY r.trial_index",
                            "c1");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0][2], rows[0][0]);  // Left: the first shown
  EXPECT_EQ(rows[1][2], rows[1][1]);  // Right: the second
  EXPECT_NE(rows[0][0], rows[1][0]);  // the pair in both positions
  // Each screenshot: the first level's render on the left half, the second's on the right.
  for (int i = 0; i < 2; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "trial-%03d.png", i);
    Result<Image> shot = read_image(dir / "shots" / name);
    ASSERT_TRUE(shot.ok());
    const glm::vec3 left = mean_colour(*shot, 206, 209, 100, 100), right = mean_colour(*shot, 718, 209, 100, 100);
    const glm::vec3 want_left = rows[size_t(i)][0] == "none" ? red : blue, want_right = rows[size_t(i)][1] == "none" ? red : blue;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(left[k], want_left[k], 2.0 / 255) << name;
      EXPECT_NEAR(right[k], want_right[k], 2.0 / 255) << name;
    }
  }
}

TEST(SessionGui, AMatchAdjustsTheLiveShaderAndStoresItsTrajectory) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  const glm::vec3 green{0.1f, 0.7f, 0.2f};
  solid_png(dir / "target.png", green, 80, 80);
  test::write_file(dir / "p.toml", R"([study]
name = "match-gui"
[factors]
reference = ["t1"]
[response]
method = "matching"
target_factor = "reference"
parameters.rho_d = { min = 0, max = 1, start = 0.5, step = 0.05 }
parameters.alpha = { min = 0.02, max = 0.5, start = 0.2, step = 0.02 }
targets.t1 = { image = "target.png" }
[design]
repetitions = 2
shuffle_within_block = false
)");
  const pid_t pid = start(dir / "p.toml", "m1", dir / "s.db", "screen", {"--screenshot-dir", (dir / "shots").string()});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return");
  std::this_thread::sleep_for(500ms);
  keys("q q q e Return");  // rho_d 0.5 -> 0.65, alpha 0.2 -> 0.22
  std::this_thread::sleep_for(500ms);
  keys("a Return");  // rho_d 0.45
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  const auto params = rows_of(dir / "s.db",
                              "SELECT r.trial_index, p.name, p.value FROM response_parameter p JOIN response r ON r.id = "
                              "p.response_id JOIN session s ON s.id = r.session_id WHERE s.participant_id = ? "
                              "ORDER BY r.trial_index, p.name",
                              "m1");
  ASSERT_EQ(params.size(), 4u);
  EXPECT_EQ(params[0][1], "alpha");
  EXPECT_NEAR(std::stod(params[0][2]), 0.22, 1e-9);
  EXPECT_NEAR(std::stod(params[1][2]), 0.65, 1e-9);
  EXPECT_NEAR(std::stod(params[2][2]), 0.2, 1e-9);
  EXPECT_NEAR(std::stod(params[3][2]), 0.45, 1e-9);
  // The trajectory: the start and one step per key press, timed from the onset.
  const auto steps = rows_of(dir / "s.db",
                             "SELECT a.trial_index, a.parameters, a.t_ms FROM adjustment a JOIN session s ON s.id = "
                             "a.session_id WHERE s.participant_id = ? ORDER BY a.trial_index, a.step",
                             "m1");
  ASSERT_EQ(steps.size(), 5u + 2u);
  EXPECT_EQ(steps[0][1], "rho_d=0.5;alpha=0.20000000000000001");
  EXPECT_EQ(std::stod(steps[0][2]), 0.0);
  for (int i = 1; i < 5; ++i) EXPECT_GT(std::stod(steps[size_t(i)][2]), std::stod(steps[size_t(i - 1)][2]));
  // The target is shown beside the live stimulus, not over it.
  Result<Image> shot = read_image(dir / "shots" / "trial-000.png");
  ASSERT_TRUE(shot.ok());
  const glm::vec3 target = mean_colour(*shot, 718, 209, 100, 100);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(target[k], green[k], 2.0 / 255);
  const glm::vec3 live = mean_colour(*shot, 206, 209, 100, 100);
  EXPECT_GT(std::abs(live[1] - green[1]) + std::abs(live[0] - green[0]), 0.05f);  // the live render, not the target
}

TEST(SessionGui, ADisplayProfileDrawsTheStimulusAtItsVisualAngle) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  const std::filesystem::path renders = dir / "set" / "bunny" / "renders";
  std::filesystem::create_directories(renders);
  solid_png(renders / "none_top_whole.png", {0.9f, 0.9f, 0.9f}, 96, 96);
  // 1024 px over 40 cm at 50 cm: 5 degrees are 2 x 50 x tan(2.5 deg) = 4.366 cm = 111.8 px.
  test::write_file(dir / "p.toml", R"([study]
name = "display-gui"
[scale]
values = [0, 1]
[stimuli]
geometries = ["bunny"]
textures = ["none"]
set = "set"
[factors]
lighting = ["top"]
area = ["whole"]
[display]
width_cm = 40
width_px = 1024
distance_cm = 50
stimulus_deg = 5
gamma = 2.2
)");
  const pid_t pid = start(dir / "p.toml", "d1", dir / "s.db", "screen", {"--screenshot-dir", (dir / "shots").string()});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return 1");
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  Result<Image> shot = read_image(dir / "shots" / "trial-000.png");
  ASSERT_TRUE(shot.ok());
  // The stimulus spans 112 px about the region's centre (512, 259): in at +-50, out at +-62.
  const float px = float(2 * 50 * std::tan(2.5 * M_PI / 180) / 40 * 1024);
  EXPECT_NEAR(px, 111.8f, 0.1f);
  // The image's drive value: sRGB 0.9 decoded to linear, then through the 2.2 gamma's inverse.
  const float lin = std::pow((0.9f + 0.055f) / 1.055f, 2.4f), drive = std::pow(lin, 1.0f / 2.2f);
  for (int dx : {-50, 0, 50}) EXPECT_NEAR(shot->at(512 + dx, 259, 0), drive, 2.0 / 255) << dx;
  for (int dx : {-62, 62}) EXPECT_LT(shot->at(512 + dx, 259, 0), 0.3f) << dx;
  for (int dy : {-62, 62}) EXPECT_LT(shot->at(512, 259 + dy, 0), 0.3f) << dy;
}

TEST(SessionGui, ALocalTrialShowsTheWholeObjectWithTheAreaMarked) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  const std::filesystem::path renders = dir / "set" / "bunny" / "renders";
  std::filesystem::create_directories(renders);
  const glm::vec3 whole{0.2f, 0.3f, 0.8f}, zoom{0.8f, 0.2f, 0.2f};
  solid_png(renders / "none_top_whole.png", whole);
  solid_png(renders / "none_top_local.png", zoom);
  test::write_file(renders / "local_mark.json", R"({"u": 0.5, "v": 0.5, "radius": 0.25})");
  test::write_file(dir / "p.toml", R"([study]
name = "local-gui"
[scale]
values = [0, 1]
[stimuli]
geometries = ["bunny"]
textures = ["none"]
set = "set"
[factors]
lighting = ["top"]
area = ["local"]
)");
  const pid_t pid = start(dir / "p.toml", "l1", dir / "s.db", "screen", {"--screenshot-dir", (dir / "shots").string()});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return 1");
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  Result<Image> shot = read_image(dir / "shots" / "trial-000.png");
  ASSERT_TRUE(shot.ok());
  // The whole render fills the region's height (518 px) about its centre (512, 259), not the zoom;
  // the ring (radius 0.25 of the height, 129.5 px) is yellow.
  const glm::vec3 centre = mean_colour(*shot, 482, 229, 60, 60);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(centre[k], whole[k], 2.0 / 255);
  const glm::vec3 ring = mean_colour(*shot, 510, 129, 4, 2);
  EXPECT_GT(ring[0], 0.85f);
  EXPECT_GT(ring[1], 0.75f);
  EXPECT_LT(ring[2], 0.3f);
}

TEST(SessionGui, DynamicViewOnScreenIsTurnedByTheParticipant) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  const std::string ex = std::string(LUCENT_SOURCE_DIR) + "/stimuli/examples/default-opaque-diffused.toml";
  test::write_file(dir / "p.toml", R"([study]
name = "dynamic-gui"
[scale]
values = [0, 1, 2]
[stimuli]
geometries = ["scene"]
textures = ["none"]
[stimuli.screen]
scene.none = ")" + ex + R"("
[factors]
lighting = ["top"]
view = ["dynamic"]
)");
  const pid_t pid = start(dir / "p.toml", "v1", dir / "s.db", "screen", {"--screenshot-dir", (dir / "shots").string()});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return");
  std::this_thread::sleep_for(600ms);
  keys("Right Right Right");  // 30 degrees about the object
  std::this_thread::sleep_for(600ms);
  keys("2");
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  EXPECT_EQ(stored(dir / "s.db", "v1").ratings, (std::vector<int>{2}));
  const std::string events = test::read_file(dir / "s-sessions" / "study-dynamicGui_subject-v1_session-1_events.tsv");
  EXPECT_NE(events.find("\tview\tazimuth +30 elevation +0"), std::string::npos) << events;
  Result<Image> first = read_image(dir / "shots" / "trial-000.png");
  Result<Image> turned = read_image(dir / "shots" / "trial-000-view03.png");
  ASSERT_TRUE(first.ok() && turned.ok());
  // The object turned: its picture in the stimulus region changed.
  EXPECT_GT(middle_difference(stimulus_region(*first), stimulus_region(*turned)), 0.01);
}

TEST(SessionGui, APairedComparisonInSequenceAnswersOnlyAfterBothWereShown) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  const std::filesystem::path renders = dir / "set" / "bunny" / "renders";
  std::filesystem::create_directories(renders);
  const glm::vec3 red{0.8f, 0.1f, 0.1f}, blue{0.1f, 0.2f, 0.9f};
  solid_png(renders / "none_top_whole.png", red);
  solid_png(renders / "texture1_top_whole.png", blue);
  test::write_file(dir / "p.toml", R"([study]
name = "sequence-gui"
[stimuli]
geometries = ["bunny"]
textures = ["none", "texture1"]
set = "set"
[factors]
lighting = ["top"]
area = ["whole"]
[response]
method = "paired"
factor = "texture"
layout = "sequence"
)");
  const pid_t pid = start(dir / "p.toml", "q1", dir / "s.db", "screen", {"--screenshot-dir", (dir / "shots").string()});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return");
  std::this_thread::sleep_for(300ms);
  keys("1");  // while the first is still on screen: not an answer yet
  std::this_thread::sleep_for(3000ms);
  keys("2");
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  const auto rows = rows_of(dir / "s.db",
                            "SELECT t.first_level, t.second_level, r.choice, r.rt_ms FROM response r JOIN trial t ON "
                            "t.session_id = r.session_id AND t.trial_index = r.trial_index JOIN session s ON s.id = "
                            "r.session_id WHERE s.participant_id = ?",
                            "q1");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0][2], rows[0][1]);  // 2: the second shown
  EXPECT_GT(std::stod(rows[0][3]), 2500.0);  // answered after both were shown
  // The first frame shows the first level alone, over the whole region.
  Result<Image> shot = read_image(dir / "shots" / "trial-000.png");
  ASSERT_TRUE(shot.ok());
  const glm::vec3 c = mean_colour(*shot, 462, 209, 100, 100), want = rows[0][0] == "none" ? red : blue;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], want[k], 2.0 / 255);
}

TEST(SessionGui, ACalibratedLiveRenderIsDrivenThroughTheScreensInverseResponse) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  const std::string ex = std::string(LUCENT_SOURCE_DIR) + "/stimuli/examples/default-opaque-diffused.toml";
  // 300 px on a 40 cm, 1024-pixel screen at 50 cm: 2 atan(5.859 / 50) = 13.366 degrees.
  const double deg = 2 * std::atan(300.0 / 1024 * 40 / 2 / 50) * 180 / M_PI;
  test::write_file(dir / "p.toml", R"([study]
name = "calibrated-gui"
[scale]
values = [0, 1]
[stimuli]
geometries = ["scene"]
textures = ["none"]
[stimuli.screen]
scene.none = ")" + ex + R"("
[factors]
lighting = ["top"]
[display]
width_cm = 40
width_px = 1024
distance_cm = 50
gamma = 1.6
stimulus_deg = )" + std::to_string(deg) + "\n");
  const pid_t pid = start(dir / "p.toml", "g1", dir / "s.db", "screen", {"--screenshot-dir", (dir / "shots").string()});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return 1");
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  Result<Image> shot = read_image(dir / "shots" / "trial-000.png");
  ASSERT_TRUE(shot.ok());
  // The offline render at the stimulus's 300 px, decoded from sRGB and driven through gamma 1.6.
  int w = 0, h = 0;
  {
    const std::string spec = test::read_file(ex);
    auto value = [&](const char* key, int fallback) {
      const size_t at = spec.find(std::string("\n") + key + " = ");
      return at == std::string::npos ? fallback : std::stoi(spec.substr(at + std::strlen(key) + 4));
    };
    w = value("width", 800);
    h = value("height", 600);
  }
  const int rw = 300, rh = int(300.0 * h / w);
  const std::filesystem::path out = dir / "offline.png";
  ASSERT_EQ(test::run_command(std::string("'") + LUCENT_BINARY + "' render '" + ex + "' --lighting top --width " +
                              std::to_string(rw) + " --height " + std::to_string(rh) + " --out '" + out.string() + "'").code, 0);
  Result<Image> ref = read_image(out);
  ASSERT_TRUE(ref.ok());
  const int x0 = int(0.5f * (1024 - rw)), y0 = int(0.5f * (518 - rh));
  double diff = 0;
  int n = 0;
  for (int y = rh / 2 - 30; y < rh / 2 + 30; ++y)
    for (int x = rw / 2 - 40; x < rw / 2 + 40; ++x)
      for (int c = 0; c < 3; ++c, ++n) {
        const float lin = ref->at(x, y, c) <= 0.04045f ? ref->at(x, y, c) / 12.92f : std::pow((ref->at(x, y, c) + 0.055f) / 1.055f, 2.4f);
        diff += std::abs(shot->at(x0 + x, y0 + y, c) - std::pow(lin, 1.0f / 1.6f));
      }
  EXPECT_LT(diff / n, 3.0 / 255) << "mean difference " << diff / n;
  // And not the uncorrected sRGB picture: gamma 1.6 drives mid-greys visibly higher.
  double srgb = 0;
  for (int y = rh / 2 - 30; y < rh / 2 + 30; ++y)
    for (int x = rw / 2 - 40; x < rw / 2 + 40; ++x)
      for (int c = 0; c < 3; ++c) srgb += std::abs(shot->at(x0 + x, y0 + y, c) - ref->at(x, y, c));
  EXPECT_GT(srgb / n, 4.0 * diff / n);
}

TEST(SessionGui, ALocalTrialOfALiveStimulusRingsItsLocalArea) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  // The default scene with its local area at the bounding box's centre (which the whole view
  // looks at: the ring is centred in the region) and a local view half as wide as the whole one.
  test::write_file(dir / "stim.toml", test::read_file(std::string(LUCENT_SOURCE_DIR) +
                                                      "/stimuli/examples/default-opaque-diffused.toml") +
                                          "\n[camera]\nlocal_target = [0.5, 0.5, 0.5]\nlocal_margin = 0.55\n");
  test::write_file(dir / "p.toml", R"([study]
name = "local-live-gui"
[scale]
values = [0, 1]
[stimuli]
geometries = ["scene"]
textures = ["none"]
[stimuli.screen]
scene.none = "stim.toml"
[factors]
lighting = ["top"]
area = ["local"]
)");
  const pid_t pid = start(dir / "p.toml", "r1", dir / "s.db", "screen", {"--screenshot-dir", (dir / "shots").string()});
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return 1");
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  EXPECT_EQ(wait_exit(pid), 0);
  Result<Image> shot = read_image(dir / "shots" / "trial-000.png");
  ASSERT_TRUE(shot.ok());
  // Radius 0.5 x 0.55 / 1.1 of the region's 518 px = 129.5 px about (512, 259): yellow there.
  const glm::vec3 ring = mean_colour(*shot, 510, 129, 4, 2);
  EXPECT_GT(ring[0], 0.85f);
  EXPECT_GT(ring[1], 0.75f);
  EXPECT_LT(ring[2], 0.3f);
  const glm::vec3 inside = mean_colour(*shot, 490, 200, 40, 20);  // the object, not the ring
  EXPECT_LT(std::abs(inside[0] - inside[2]), 0.2f);
}

}  // namespace
}  // namespace lucent
