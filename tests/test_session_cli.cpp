// `lucent session` and `lucent import` as processes: SIGKILL at many points of a session, then
// resume; headless answers from a CSV; the import's all-or-nothing refusal.
#include <gtest/gtest.h>

#include <sqlite3.h>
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
