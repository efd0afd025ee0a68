// The session window under Xvfb, typed into by xdotool as a participant would; the database then
// holds exactly what was typed. CTest runs this under xvfb-run.
#include <gtest/gtest.h>

#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <thread>

#include <nlohmann/json.hpp>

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

Stored stored(const std::filesystem::path& db, const std::string& participant) {
  Stored out;
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h,
                     "SELECT r.rating, s.status FROM response r JOIN session s ON s.id = r.session_id "
                     "WHERE s.participant_id = ? ORDER BY r.trial_index",
                     -1, &s, nullptr);
  sqlite3_bind_text(s, 1, participant.c_str(), -1, SQLITE_TRANSIENT);
  while (sqlite3_step(s) == SQLITE_ROW) {
    out.ratings.push_back(sqlite3_column_int(s, 0));
    out.status = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
  }
  sqlite3_finalize(s);
  sqlite3_close(h);
  return out;
}

void keys(const std::string& k) { ASSERT_EQ(sh("xdotool key --delay 150 " + k), 0) << k; }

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
  // Each geometry/texture names a stimulus file: here the shipped examples (the default scene).
  const std::string ex = std::string(LUCENT_SOURCE_DIR) + "/stimuli/examples/";
  test::write_file(dir / "p.toml", std::string(kFourTrials) + "[stimuli.screen]\nbunny.none = \"" + ex +
                                       "default-opaque-diffused.toml\"\nbunny.texture1 = \"" + ex +
                                       "default-reversed-back.toml\"\n");
  const pid_t pid = start(dir / "p.toml", "s1", dir / "s.db", "screen");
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
  // A stimulus set's layout (GEOMETRY/renders/TEXTURE_LIGHTING_AREA.png), filled with one render.
  const std::filesystem::path renders = dir / "set" / "bunny" / "renders";
  std::filesystem::create_directories(renders);
  ASSERT_EQ(test::run_command(std::string("'") + LUCENT_BINARY + "' render --out '" + (dir / "one.png").string() +
                              "' --width 96 --height 72").code, 0);
  for (const char* f : {"none_top_whole.png", "none_back_whole.png", "texture1_top_whole.png", "texture1_back_whole.png"})
    std::filesystem::copy_file(dir / "one.png", renders / f);
  std::string protocol = kFourTrials;
  const std::string line = "textures = [\"none\", \"texture1\"]";
  protocol.replace(protocol.find(line), line.size(), line + "\nset = \"set\"");
  test::write_file(dir / "p.toml", protocol);
  const pid_t pid = start(dir / "p.toml", "s1", dir / "s.db", "screen");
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
  // A set that lacks a render some trial needs is refused before the first trial, naming it.
  std::filesystem::remove(renders / "texture1_back_whole.png");
  test::ProcessRun r = test::run_command(std::string("'") + LUCENT_BINARY + "' session '" + (dir / "p.toml").string() +
                                         "' --participant s3 --db '" + (dir / "t.db").string() + "' --present screen");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("lacks 1 render(s)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("texture1_back_whole.png"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace lucent
