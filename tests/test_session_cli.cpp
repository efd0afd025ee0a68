// `lucent session` and `lucent import` as processes: SIGKILL at many points of a session, then
// resume; headless answers from a CSV; the import's all-or-nothing refusal.
#include <gtest/gtest.h>

#include <sqlite3.h>
#include <algorithm>
#include <map>

#include "experiment/protocol.h"
#include "experiment/schedule.h"
#include "experiment/session.h"
#include "test_support.h"

namespace lucent {
namespace {

using test::TempDir;

const std::string kProtocol = std::string(LUCENT_SOURCE_DIR) + "/protocols/printed-texture-study.toml";

using Run = test::ProcessRun;

Run run(const std::string& env, const std::string& args) {
  return test::run_command(env + " '" + std::string(LUCENT_BINARY) + "' " + args);
}

// trial_index -> rating of the session in `db` (one session).
std::map<int, int> responses(const std::filesystem::path& db, int* total_rows = nullptr) {
  std::map<int, int> out;
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h, "SELECT trial_index, rating FROM response", -1, &s, nullptr);
  int rows = 0;
  while (sqlite3_step(s) == SQLITE_ROW) {
    out[sqlite3_column_int(s, 0)] = sqlite3_column_int(s, 1);
    ++rows;
  }
  sqlite3_finalize(s);
  sqlite3_close(h);
  if (total_rows) *total_rows = rows;
  return out;
}

std::string session_args(const std::filesystem::path& db) {
  return "session '" + kProtocol + "' --participant p01 --db '" + db.string() + "' --simulate 11";
}

TEST(SessionFaults, KilledAnywhereResumesWithoutGapsOrDuplicates) {
  TempDir dir;
  // The reference: one uninterrupted session.
  ASSERT_EQ(run("", session_args(dir / "ref.db")).code, 0);
  const std::map<int, int> reference = responses(dir / "ref.db");
  ASSERT_EQ(reference.size(), 120u);

  for (int k : {1, 2, 3, 17, 30, 31, 59, 90, 119, 120}) {
    SCOPED_TRACE("killed at response " + std::to_string(k));
    const std::filesystem::path db = dir / ("k" + std::to_string(k) + ".db");
    // Killed between the INSERT and the COMMIT of response k: it must vanish, the k - 1 before it stay.
    test::ProcessRun a = run("LUCENT_FAULT_KILL_AT=" + std::to_string(k), session_args(db));
    ASSERT_TRUE(a.killed) << a.output;
    int rows = 0;
    EXPECT_EQ(responses(db, &rows).size(), size_t(k - 1));
    // Killed again right after 3 more commits of the resumed run: those stay.
    if (k + 3 <= 120) {
      test::ProcessRun b = run("LUCENT_FAULT_KILL_AFTER=3", session_args(db));
      ASSERT_TRUE(b.killed) << b.output;
      if (k > 1) {
        EXPECT_NE(b.output.find("resumed at " + std::to_string(k - 1) + " answered"), std::string::npos) << b.output;
      }
      EXPECT_EQ(responses(db).size(), size_t(k - 1 + 3));
    }
    // Then the session runs to its end.
    test::ProcessRun c = run("", session_args(db));
    ASSERT_EQ(c.code, 0) << c.output;
    const std::map<int, int> got = responses(db, &rows);
    EXPECT_EQ(rows, 120);  // no duplicates
    EXPECT_EQ(got, reference);  // no gaps, and the same schedule and answers
  }
}

TEST(SessionFaults, AFinishedSessionIsNotRunAgainUnlessAsked) {
  TempDir dir;
  ASSERT_EQ(run("", session_args(dir / "s.db")).code, 0);
  test::ProcessRun again = run("", session_args(dir / "s.db"));
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.output.find("a rerun runs it again as a new session (--rerun)"), std::string::npos) << again.output;
  test::ProcessRun rerun = run("", session_args(dir / "s.db") + " --rerun");
  EXPECT_EQ(rerun.code, 0) << rerun.output;
  int rows = 0;
  responses(dir / "s.db", &rows);
  EXPECT_EQ(rows, 240);
}

// participant -> (trial_index -> times stored), and each participant's session status.
struct PerParticipant {
  std::map<std::string, std::map<int, int>> stored;
  std::map<std::string, std::string> status;
};
PerParticipant per_participant(const std::filesystem::path& db) {
  PerParticipant out;
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h, "SELECT s.participant_id, r.trial_index FROM response r JOIN session s ON s.id = r.session_id",
                     -1, &s, nullptr);
  while (sqlite3_step(s) == SQLITE_ROW)
    ++out.stored[reinterpret_cast<const char*>(sqlite3_column_text(s, 0))][sqlite3_column_int(s, 1)];
  sqlite3_finalize(s);
  sqlite3_prepare_v2(h, "SELECT participant_id, status FROM session", -1, &s, nullptr);
  while (sqlite3_step(s) == SQLITE_ROW)
    out.status[reinterpret_cast<const char*>(sqlite3_column_text(s, 0))] = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
  sqlite3_finalize(s);
  sqlite3_close(h);
  return out;
}

TEST(SessionFaults, FourBoothsOnOneDatabaseStoreEveryResponseOnce) {
  // Four runners write the same SQLite file at once, a participant each (simulated sessions of
  // 120 trials, each response its own transaction): every response of every one is stored, once.
  TempDir dir;
  const std::filesystem::path db = dir / "shared.db";
  std::string line = "(";
  for (int b = 1; b <= 4; ++b)
    line += "('" + std::string(LUCENT_BINARY) + "' session '" + kProtocol + "' --participant booth" + std::to_string(b) +
            " --db '" + db.string() + "' --simulate " + std::to_string(20 + b) + " > '" + (dir / ("b" + std::to_string(b))).string() +
            ".log' 2>&1; echo $? > '" + (dir / ("b" + std::to_string(b))).string() + ".rc') & ";
  line += "wait)";
  ASSERT_EQ(test::run_command(line).code, 0);
  const PerParticipant p = per_participant(db);
  for (int b = 1; b <= 4; ++b) {
    const std::string who = "booth" + std::to_string(b);
    SCOPED_TRACE(who + ": " + test::read_file(dir / ("b" + std::to_string(b) + ".log")));
    EXPECT_EQ(test::read_file(dir / ("b" + std::to_string(b) + ".rc")), "0\n");
    ASSERT_EQ(p.stored.count(who), 1u);
    EXPECT_EQ(p.stored.at(who).size(), 120u);
    for (const auto& [trial, times] : p.stored.at(who)) EXPECT_EQ(times, 1) << "trial " << trial;
    EXPECT_EQ(p.status.at(who), "finished");
  }
}

TEST(SessionFaults, ALockHeldByAKilledRunnerDoesNotBlockTheNextSession) {
  // A runner killed inside its write transaction (between a response's INSERT and its COMMIT):
  // the next booth's session on the same file runs whole, and the killed one resumes.
  TempDir dir;
  const std::filesystem::path db = dir / "shared.db";
  auto args = [&](const std::string& who) {
    return "session '" + kProtocol + "' --participant " + who + " --db '" + db.string() + "' --simulate 5";
  };
  test::ProcessRun killed = run("LUCENT_FAULT_KILL_AT=7", args("k1"));
  ASSERT_TRUE(killed.killed) << killed.output;
  test::ProcessRun next = run("", args("k2"));
  EXPECT_EQ(next.code, 0) << next.output;
  test::ProcessRun resumed = run("", args("k1"));
  EXPECT_EQ(resumed.code, 0) << resumed.output;
  const PerParticipant p = per_participant(db);
  EXPECT_EQ(p.stored.at("k2").size(), 120u);
  EXPECT_EQ(p.stored.at("k1").size(), 120u);
  for (const auto& [who, trials] : p.stored)
    for (const auto& [trial, times] : trials) EXPECT_EQ(times, 1) << who << " trial " << trial;
}

TEST(SessionHeadless, AnswersComeFromTheCsvByCondition) {
  TempDir dir;
  Result<experiment::Protocol> p = experiment::load_protocol(kProtocol);
  ASSERT_TRUE(p.ok());
  // Every condition with a rating derived from it, in an order unrelated to the schedule.
  const experiment::Schedule any = experiment::make_schedule(*p, 3, 777);
  std::string csv = "participant,geometry,texture,lighting,area,view,rating,rt_ms\n";
  std::map<std::string, int> expected;
  for (const auto& t : any.trials) {
    const auto& c = t.condition;
    const int rating = int((c.geometry.size() + c.texture.size() + c.lighting.size() + c.area.size()) % 7);
    expected[c.describe()] = rating;
    csv += "p01," + c.geometry + "," + c.texture + "," + c.lighting + "," + c.area + "," + c.view + "," +
           std::to_string(rating) + ",1500\n";
  }
  test::write_file(dir / "answers.csv", csv);
  test::ProcessRun r = run("", "session '" + kProtocol + "' --participant p01 --db '" + (dir / "h.db").string() +
                      "' --headless --responses '" + (dir / "answers.csv").string() + "'");
  ASSERT_EQ(r.code, 0) << r.output;
  sqlite3* h = nullptr;
  sqlite3_open((dir / "h.db").c_str(), &h);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h,
                     "SELECT t.geometry, t.texture, t.lighting, t.area, t.view, r.rating, r.rt_ms, s.kind FROM response r "
                     "JOIN trial t USING (session_id, trial_index) JOIN session s ON s.id = r.session_id",
                     -1, &s, nullptr);
  int n = 0;
  while (sqlite3_step(s) == SQLITE_ROW) {
    auto col = [&](int i) { return std::string(reinterpret_cast<const char*>(sqlite3_column_text(s, i))); };
    const experiment::Condition c{col(0), col(1), col(2), col(3), col(4)};
    ASSERT_EQ(expected.count(c.describe()), 1u) << "a stored condition the file never named: " << c.describe();
    EXPECT_EQ(sqlite3_column_int(s, 5), expected.at(c.describe())) << c.describe();
    EXPECT_DOUBLE_EQ(sqlite3_column_double(s, 6), 1500.0);
    EXPECT_EQ(col(7), "headless");
    ++n;
  }
  sqlite3_finalize(s);
  sqlite3_close(h);
  EXPECT_EQ(n, 120);

  // A file missing a condition stops the session there; it stays resumable.
  test::write_file(dir / "short.csv", csv.substr(0, csv.find('\n', csv.size() / 2) + 1));
  test::ProcessRun part = run("", "session '" + kProtocol + "' --participant p01 --db '" + (dir / "short.db").string() +
                         "' --headless --responses '" + (dir / "short.csv").string() + "'");
  EXPECT_EQ(part.code, 2);
  EXPECT_NE(part.output.find("no rating for trial"), std::string::npos) << part.output;
}

TEST(SessionHeadless, EveryShippedProtocolRunsSimulatedAndTheFormAndRowComeFromTheCommandLine) {
  TempDir dir;
  const std::string protocols = std::string(LUCENT_SOURCE_DIR) + "/protocols/";
  for (const char* name : {"slider-translucency", "paired-texture", "matching-shader", "conditions-example"}) {
    test::ProcessRun r = run("", "session '" + protocols + name + ".toml' --participant s1 --db '" +
                                     (dir / (std::string(name) + ".db")).string() + "' --simulate 5");
    EXPECT_EQ(r.code, 0) << name << ": " << r.output;
    EXPECT_NE(r.output.find("finished:"), std::string::npos) << r.output;
    test::ProcessRun t = run("", "tables --db '" + (dir / (std::string(name) + ".db")).string() + "' --out '" +
                                     (dir / name).string() + "' --format csv,md,psychds");
    EXPECT_EQ(t.code, 0) << name << ": " << t.output;
  }
  // A required field left empty is refused before the first trial, naming the field; nothing is stored.
  const std::string slider = protocols + "slider-translucency.toml";
  test::ProcessRun bad = run("", "session '" + slider + "' --participant P07 --db '" + (dir / "f.db").string() +
                                     "' --headless --responses x.csv --info vision=normal");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("participant_info.age (Age (years)): required, and left empty"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "f-sessions"));
  // --info and --latin-row participant: P07 takes row 6 (of the 2 rows the lighting blocks have: 0).
  std::string csv = "participant,geometry,texture,lighting,value\n";
  for (const char* g : {"dragon", "bunny", "buddha", "armadillo"})
    for (const char* t : {"none", "texture1", "texture2"})
      for (const char* l : {"diffused", "back"})
        for (int rep = 0; rep < 2; ++rep) csv += std::string("P07,") + g + "," + t + "," + l + ",42.5\n";
  test::write_file(dir / "v.csv", csv);
  test::ProcessRun ok = run("", "session '" + slider + "' --participant P07 --db '" + (dir / "f.db").string() +
                                    "' --headless --responses '" + (dir / "v.csv").string() +
                                    "' --info age=41,vision=corrected --latin-row participant");
  ASSERT_EQ(ok.code, 0) << ok.output;
  EXPECT_NE(ok.output.find("Latin-square row 6"), std::string::npos) << ok.output;
  const std::string data = test::read_file(dir / "f-sessions" / "study-sliderTranslucency_subject-P07_session-1_data.csv");
  EXPECT_EQ(std::count(data.begin(), data.end(), '\n'), 49);
  EXPECT_NE(data.find(",42.5,"), std::string::npos);
  test::ProcessRun t = run("", "tables --db '" + (dir / "f.db").string() + "' --out '" + (dir / "ft").string() + "' --format csv");
  ASSERT_EQ(t.code, 0) << t.output;
  EXPECT_EQ(test::read_file(dir / "ft" / "participants.tsv"), "participant_id\tage\tvision\thandedness\nP07\t41\tcorrected\tn/a\n");
  EXPECT_NE(t.output.find("1 live participant(s) on 2 Latin-square rows (1, 0): the block order is unbalanced"),
            std::string::npos)
      << t.output;
}

TEST(ImportCli, RefusesABadFileWholeAndImportsAGoodOne) {
  TempDir dir;
  test::write_file(dir / "bad.csv",
                   "participant,geometry,texture,lighting,area,view,rating\n"
                   "a,bunny,none,top,whole,fixed,2\n"
                   "a,bunny,none,top,whole,fixed,3\n"
                   "b,bunny,shiny,top,whole,fixed,3\n");
  test::ProcessRun bad = run("", "import '" + kProtocol + "' --db '" + (dir / "i.db").string() + "' --csv '" + (dir / "bad.csv").string() + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("line 3: participant 'a' rates bunny / none / top / whole / fixed more often"), std::string::npos)
      << bad.output;
  EXPECT_NE(bad.output.find("line 4: unknown texture 'shiny'"), std::string::npos) << bad.output;
  EXPECT_TRUE(responses(dir / "i.db").empty());
  test::write_file(dir / "good.csv",
                   "participant,geometry,texture,lighting,area,view,rating,timestamp\n"
                   "a,bunny,none,top,whole,fixed,2,2023-05-01T10:00:00Z\n"
                   "b,dragon,texture2,back,local,fixed,6,2023-05-01T10:01:00Z\n");
  test::ProcessRun good = run("", "import '" + kProtocol + "' --db '" + (dir / "i.db").string() + "' --csv '" + (dir / "good.csv").string() + "'");
  EXPECT_EQ(good.code, 0) << good.output;
  EXPECT_NE(good.output.find("imported 2 responses of 2 participants"), std::string::npos);
  test::ProcessRun twice = run("", "import '" + kProtocol + "' --db '" + (dir / "i.db").string() + "' --csv '" + (dir / "good.csv").string() + "'");
  EXPECT_EQ(twice.code, 2);
  int rows = 0;
  responses(dir / "i.db", &rows);
  EXPECT_EQ(rows, 2);
}

}  // namespace
}  // namespace lucent
