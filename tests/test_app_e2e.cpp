// The application end to end under Xvfb, driven by xdotool: a bake of the default scene, the
// candidates and texture 1/2, the export, a short session in the participant's window, the
// tables; then the files and the database are checked. A screenshot of each workspace is left
// in the test's output folder (LUCENT_APP_SCREENSHOTS, when set, keeps them) for a person.
#include <gtest/gtest.h>

#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace lucent {
namespace {

using namespace std::chrono_literals;

// A stimulus set small enough to build in seconds (the default scene).

// The stage in the session's status file (the app's experimenter view), waiting up to `seconds`
// for it to become `want`; returns what it last read.
std::string wait_for_stage(const std::filesystem::path& status, const std::string& want, int seconds) {
  std::string stage;
  for (int i = 0; i < seconds * 10; ++i) {
    if (std::filesystem::exists(status)) {
      const nlohmann::json j = nlohmann::json::parse(test::read_file(status), nullptr, false);
      if (!j.is_discarded()) stage = j.value("stage", std::string());
      if (stage == want) return stage;
    }
    std::this_thread::sleep_for(100ms);
  }
  return stage;
}

bool alive(pid_t pid) {
  int status = 0;
  return waitpid(pid, &status, WNOHANG) == 0;
}

const char* kTwoTrials = R"(
[study]
name = "app-test"
instructions = "Rate each one."
[scale]
values = [0, 1, 2, 3, 4, 5, 6]
[stimuli]
geometries = ["bunny"]
textures = ["none", "texture1"]
[factors]
lighting = ["top"]
area = ["whole"]
view = ["fixed"]
[[parts]]
view = "fixed"
lighting = ["top"]
area = ["whole"]
)";

int sh(const std::string& c) { return std::system(c.c_str()); }
void keys(const std::string& k) { ASSERT_EQ(sh("xdotool key --delay 150 " + k), 0) << k; }

bool wait_for(const std::filesystem::path& f, int seconds) {
  for (int i = 0; i < seconds * 10; ++i) {
    if (std::filesystem::exists(f)) return true;
    std::this_thread::sleep_for(100ms);
  }
  return false;
}

// Presses `k` and waits for `f`; on a loaded machine a key can reach the window before its first
// frame, so the keys are sent again every 30 s (a job that is already running ignores them).
bool press_until(const std::string& k, const std::filesystem::path& f, int seconds) {
  for (int waited = 0; waited < seconds; waited += 30) {
    if (sh("xdotool key --delay 150 " + k) != 0) return false;
    if (wait_for(f, 30)) return true;
  }
  return false;
}

int count_responses(const std::filesystem::path& db) {
  sqlite3* h = nullptr;
  if (sqlite3_open(db.c_str(), &h) != SQLITE_OK) return -1;
  sqlite3_stmt* s = nullptr;
  int n = -1;
  if (sqlite3_prepare_v2(h, "SELECT count(*) FROM response", -1, &s, nullptr) == SQLITE_OK && sqlite3_step(s) == SQLITE_ROW)
    n = sqlite3_column_int(s, 0);
  sqlite3_finalize(s);
  sqlite3_close(h);
  return n;
}

// The stored ratings in trial order.
std::vector<int> stored_ratings(const std::filesystem::path& db) {
  std::vector<int> out;
  sqlite3* h = nullptr;
  if (sqlite3_open(db.c_str(), &h) != SQLITE_OK) return out;
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(h, "SELECT rating FROM response ORDER BY session_id, trial_index", -1, &s, nullptr) == SQLITE_OK)
    while (sqlite3_step(s) == SQLITE_ROW) out.push_back(sqlite3_column_int(s, 0));
  sqlite3_finalize(s);
  sqlite3_close(h);
  return out;
}

TEST(AppE2E, BakeTexturesExportSessionAndTablesInOneWindow) {
  if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no DISPLAY (CTest runs this under xvfb-run)";
  test::TempDir dir;
  const char* keep = std::getenv("LUCENT_APP_SCREENSHOTS");
  const std::filesystem::path out = keep && *keep ? std::filesystem::path(keep) : dir / "app";
  std::filesystem::remove_all(out);
  test::write_file(dir / "p.toml", kTwoTrials);
  test::write_file(dir / "tiny.toml", test::kTinySet);
  const pid_t pid = fork();
  if (pid == 0) {
    if (!std::freopen((dir / "app.log").c_str(), "w", stdout)) _exit(126);  // the app's log, shown on failure
    execl(LUCENT_BINARY, LUCENT_BINARY, "app", "--out", out.c_str(), "--bake-res", "256", "--bake-samples", "16",
          "--protocol", (dir / "p.toml").c_str(), "--db", (dir / "s.db").c_str(), "--participant", "e2e",
          "--set", (dir / "tiny.toml").c_str(), "--export-mm", "20", static_cast<char*>(nullptr));
    _exit(127);
  }
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name '^Lucent$' windowfocus --sync"), 0);
  std::this_thread::sleep_for(1500ms);
  ASSERT_TRUE(press_until("F2 b", out / "bake" / "ao.png", 120)) << "no bake; the app's log:\n" << test::read_file(dir / "app.log");
  std::this_thread::sleep_for(500ms);
  ASSERT_TRUE(press_until("t", out / "textures" / "contact_sheet.png", 120)) << "no textures";
  std::this_thread::sleep_for(1500ms);
  keys("p");
  ASSERT_TRUE(press_until("F3 e", out / "export" / "default_scene_texture2" / "preflight.txt", 120)) << "no export";
  std::this_thread::sleep_for(1500ms);
  keys("p");
  // A stimulus set from the Bake & textures workspace: the same build as `lucent stimuli build`.
  ASSERT_TRUE(press_until("F2 u", out / "sets" / "tiny" / "overview.png", 120)) << "no set; the app's log:\n"
                                                                                 << test::read_file(dir / "app.log");
  EXPECT_TRUE(std::filesystem::exists(out / "sets" / "tiny" / "scene" / "renders" / "texture1_diffused_whole.png"));
  std::this_thread::sleep_for(1000ms);
  keys("p");
  // The path-traced reference beside the shader in the Stimulus workspace: G starts it on the job
  // thread, passes appear as they finish, C stops it (the log says at how many spp).
  keys("F1 g");
  bool stopped = false;
  for (int i = 0; i < 100 && test::read_file(dir / "app.log").find("reference: ") == std::string::npos; ++i) {
    std::this_thread::sleep_for(100ms);
    if (i == 50) keys("p c");  // five seconds in: a screenshot with the reference shown, then cancel
  }
  {
    const std::string log = test::read_file(dir / "app.log");
    const size_t at = log.find("reference: stopped at ");
    stopped = at != std::string::npos && std::atoi(log.c_str() + at + 22) >= 1;
    EXPECT_TRUE(stopped) << log;
  }
  keys("F1 n p F4 s");
  // The participant's window: instructions, the rating of two trials, done.
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(800ms);
  // Closing the main window during the session asks first: Escape, then N, leaves it open.
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name '^Lucent$' windowfocus --sync"), 0);
  keys("Escape");
  std::this_thread::sleep_for(1000ms);
  EXPECT_TRUE(alive(pid)) << "the app closed during a session without asking";
  keys("n");
  std::this_thread::sleep_for(500ms);
  EXPECT_TRUE(alive(pid));
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("Return Return Return");
  // The app's Sessions workspace is the experimenter's view: the session's status, and Space pauses
  // and resumes it from the main window.
  const std::filesystem::path status_file = out / "session-status.json";
  ASSERT_EQ(wait_for_stage(status_file, "trial", 10), "trial");
  EXPECT_EQ(nlohmann::json::parse(test::read_file(status_file)).value("total", 0), 2);
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name '^Lucent$' windowfocus --sync"), 0);
  keys("space");
  EXPECT_EQ(wait_for_stage(status_file, "paused", 10), "paused");
  keys("p space");  // the experimenter's view while paused
  EXPECT_EQ(wait_for_stage(status_file, "trial", 10), "trial");
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name 'Lucent session' windowfocus --sync"), 0);
  std::this_thread::sleep_for(500ms);
  keys("4 5");
  std::this_thread::sleep_for(800ms);
  keys("Escape");
  for (int i = 0; i < 100 && count_responses(dir / "s.db") < 2; ++i) std::this_thread::sleep_for(100ms);
  EXPECT_EQ(stored_ratings(dir / "s.db"), (std::vector<int>{4, 5}));  // what was typed, in order
  std::this_thread::sleep_for(1500ms);  // the app notices the session window closed
  ASSERT_EQ(sh("timeout 20 xdotool search --sync --onlyvisible --name '^Lucent$' windowfocus --sync"), 0);
  keys("p");
  ASSERT_TRUE(press_until("F5 r", out / "tables" / "tables.md", 90)) << "no tables";
  std::this_thread::sleep_for(1500ms);
  keys("p Escape");
  int status = -1;
  for (int i = 0; i < 200 && waitpid(pid, &status, WNOHANG) != pid; ++i) std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(WIFEXITED(status)) << "the app did not close";
  EXPECT_EQ(WEXITSTATUS(status), 0);

  for (const char* f : {"bake/mesh.glb", "textures/texture1.png", "textures/scores.csv", "export/default_scene_texture1/default_scene_texture1.3mf",
                        "app-frames.json"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  size_t shots = 0;
  for (const auto& e : std::filesystem::directory_iterator(out / "screenshots")) shots += e.path().extension() == ".png";
  EXPECT_EQ(shots, 8u);  // Bake & textures, Export, the set, the reference, Stimulus, the paused session, Sessions, Results
  // The Export workspace showed texture 1's package with the pre-flight's places marked on it: at
  // 20 mm the default scene's fins are thinner than the printers' 0.5 mm (up to 10 places listed).
  const std::string log = test::read_file(dir / "app.log");
  const std::string says = "export view: texture 1's package, ";
  const size_t at = log.find(says);
  ASSERT_NE(at, std::string::npos) << log;
  const int marked = std::atoi(log.c_str() + at + says.size());
  EXPECT_GE(marked, 1) << log;
  EXPECT_LE(marked, 30) << log;
  EXPECT_NE(log.find("thin walls"), std::string::npos) << log;
  // That the window kept answering while work ran shows in the outputs above: the reference's
  // screenshot and its cancel were keys handled while its job was running. Frame times are the
  // bench's business; app-frames.json records them for the record only.
  const auto frames = nlohmann::json::parse(test::read_file(out / "app-frames.json"));
  std::printf("worst frame while a job ran: %.1f ms\n", frames["worst_frame_ms_during_jobs"].get<double>());
}

}  // namespace
}  // namespace lucent
