// Protocols, schedules, the session state machine and the SQLite store.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <optional>
#include <map>
#include <set>

#include "core/hash.h"
#include "core/sha256.h"
#include "experiment/responses_csv.h"
#include "experiment/session.h"
#include "test_support.h"

namespace lucent::experiment {
namespace {

using test::TempDir;
using test::write_file;

const std::filesystem::path kShipped = std::filesystem::path(LUCENT_SOURCE_DIR) / "protocols/printed-texture-study.toml";

// A small protocol: 2 geometries x 2 textures x 2 lightings x 1 area, fixed; + 1 dynamic lighting.
const char* kTiny = R"(
[study]
name = "tiny"
version = "2"
instructions = "Rate."
[scale]
values = [0, 1, 2, 3, 4, 5, 6]
labels = ["opaque", "", "", "", "", "", "transparent"]
[stimuli]
geometries = ["bunny", "dragon"]
textures = ["none", "texture1"]
[factors]
lighting = ["diffused", "back"]
area = ["whole"]
view = ["fixed", "dynamic"]
[[parts]]
view = "fixed"
lighting = ["diffused", "back"]
area = ["whole"]
[[parts]]
view = "dynamic"
lighting = ["diffused"]
area = ["whole"]
[design]
break_every = 5
)";

Protocol tiny() {
  Result<Protocol> p = parse_protocol(kTiny, "tiny.toml");
  EXPECT_TRUE(p.ok()) << p.error().message;
  return p.value();
}

TEST(Protocol, ShippedStudyIsThePapersDesign) {
  Result<Protocol> p = load_protocol(kShipped);
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(p->geometries, (std::vector<std::string>{"dragon", "bunny", "buddha", "armadillo"}));
  EXPECT_EQ(p->textures, (std::vector<std::string>{"none", "texture1", "texture2"}));
  EXPECT_EQ(p->lightings, (std::vector<std::string>{"diffused", "top", "front", "back"}));
  EXPECT_EQ(p->areas, (std::vector<std::string>{"whole", "local"}));
  ASSERT_EQ(p->scale.size(), 7u);
  EXPECT_EQ(p->scale.front().label, "opaque");
  EXPECT_EQ(p->scale.back().label, "transparent");
  // Training as the paper ran it: a reference sample for every level (Fig. 9's seven scatterer
  // densities), and the definition given to the participants (Fig. 8: light reflected at the
  // surface at 0, passing through unscattered at 6), shown on the training screen.
  for (const ScaleLevel& l : p->scale)
    EXPECT_EQ(l.reference.rfind("reference-density-" + std::to_string(l.value), 0), 0u) << l.value;
  EXPECT_NE(p->definition.find("reflects light"), std::string::npos);
  EXPECT_NE(p->definition.find("pass straight through"), std::string::npos);
  EXPECT_NE(p->definition.find("spreads under the surface"), std::string::npos);
  EXPECT_EQ(p->trials_per_participant(), 120u);  // 4 x 3 x 4 x 2 fixed + 4 x 3 x 2 dynamic
  // The protocol hash is what `sha256sum` prints for the file.
  EXPECT_EQ(p->hash, *sha256_file(kShipped));
  EXPECT_EQ(p->hash.size(), 64u);
}

void expect_refused(const std::string& text, const std::string& fragment) {
  Result<Protocol> p = parse_protocol(text, "p.toml");
  ASSERT_FALSE(p.ok()) << fragment;
  EXPECT_NE(p.error().message.find(fragment), std::string::npos) << p.error().message;
}

TEST(Protocol, AnAbsurdNumberOfTrialsIsRefusedBeforeAnyScheduleExists) {
  // 300 geometries x 120 textures x 3 conditions x 2 repetitions = 216,000 trials: over the
  // 100,000 a session may hold; 300 x 55 x 3 x 2 = 99,000 is under it and schedules them all.
  auto protocol = [](int textures) {
    std::string text = kTiny;
    std::string g = "geometries = [", t = "textures = [";
    for (int i = 0; i < 300; ++i) g += (i ? ", \"g" : "\"g") + std::to_string(i) + "\"";
    for (int i = 0; i < textures; ++i) t += (i ? ", \"t" : "\"t") + std::to_string(i) + "\"";
    text.replace(text.find("geometries = [\"bunny\", \"dragon\"]"), 32, g + "]");
    text.replace(text.find("textures = [\"none\", \"texture1\"]"), 31, t + "]");
    return text + "repetitions = 2\n";
  };
  Result<Protocol> big = parse_protocol(protocol(120), "big.toml");
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.error().message.find("big.toml: 216000 trials per participant"), std::string::npos) << big.error().message;
  EXPECT_NE(big.error().message.find("at most 100000"), std::string::npos);
  Result<Protocol> under = parse_protocol(protocol(55), "under.toml");
  ASSERT_TRUE(under.ok()) << under.error().message;
  EXPECT_EQ(under->trials_per_participant(), 99000u);
  EXPECT_EQ(make_schedule(*under, 0, 1).trials.size(), 99000u);
}

TEST(Protocol, RefusalsNameTheKeyAndLine) {
  std::string t = kTiny;
  expect_refused(t + "[extra]\nx = 1\n", "p.toml:26: extra: unknown key");
  std::string bad_light = t;
  const std::string part_light = "lighting = [\"diffused\", \"back\"]\narea = [\"whole\"]\n[[parts]]";
  bad_light.replace(bad_light.find(part_light), part_light.size(), "lighting = [\"diffused\", \"sun\"]\narea = [\"whole\"]\n[[parts]]");
  expect_refused(bad_light, "'sun' is not a level of factors.lighting");
  std::string dup = t;
  dup.replace(dup.find("view = \"dynamic\"\nlighting"), 16, "view = \"fixed\"  ");
  expect_refused(dup, "is already in an earlier part");
  std::string scale = t;
  scale.replace(scale.find("values = [0, 1"), 14, "values = [1, 0");
  expect_refused(scale, "p.toml:7: scale.values: values must increase");
  std::string labels = t;
  labels.replace(labels.find("labels = [\"opaque\", \"\""), 22, "labels = [\"opaque\"");
  expect_refused(labels, "scale.labels: expected 7 labels");
  expect_refused("[study]\nname = \"x\"\n", "scale.values");
  expect_refused(std::string(kTiny).replace(std::string(kTiny).find("[design]"), 8, "[design\n"), "p.toml:");
  std::string names = t;
  names.replace(names.find("\"bunny\", \"dragon\""), 17, "\"bunny\", \"bunny\"");
  expect_refused(names, "'bunny' is listed twice");
}

TEST(LatinSquare, BalancedForEvenAndOddOrders) {
  for (int n = 1; n <= 7; ++n) {
    const auto rows = balanced_latin_square(n);
    ASSERT_EQ(rows.size(), size_t(n % 2 ? 2 * n : n)) << n;
    std::map<std::pair<int, int>, int> follows;
    for (size_t c = 0; c < size_t(n); ++c) {
      std::map<int, int> in_column;
      for (const auto& r : rows) ++in_column[r[c]];
      for (int v = 0; v < n; ++v) EXPECT_EQ(in_column[v], n % 2 ? 2 : 1) << "n " << n << " column " << c;
    }
    for (const auto& r : rows) {
      EXPECT_EQ(std::set<int>(r.begin(), r.end()).size(), size_t(n));
      for (size_t i = 0; i + 1 < r.size(); ++i) ++follows[{r[i], r[i + 1]}];
    }
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        if (a != b) {
          EXPECT_EQ(follows[std::make_pair(a, b)], (n % 2 ? 2 : 1)) << "n " << n << ": " << a << " then " << b;
        }
  }
}

TEST(Schedule, BlockedByLightingCounterbalancedAndReproducible) {
  Result<Protocol> p = load_protocol(kShipped);
  ASSERT_TRUE(p.ok());
  std::map<std::string, std::set<int>> positions;  // lighting -> block positions over 4 participants
  for (int row = 0; row < 4; ++row) {
    const Schedule s = make_schedule(*p, row, 1234 + uint64_t(row));
    ASSERT_EQ(s.trials.size(), 120u);
    // Five blocks of 24: four fixed-view lightings, then the dynamic part.
    for (int b = 0; b < 5; ++b) {
      std::set<std::string> lights, views;
      for (int i = 24 * b; i < 24 * (b + 1); ++i) {
        EXPECT_EQ(s.trials[size_t(i)].block, b);
        lights.insert(s.trials[size_t(i)].condition.lighting);
        views.insert(s.trials[size_t(i)].condition.view);
      }
      ASSERT_EQ(lights.size(), 1u);
      ASSERT_EQ(views.size(), 1u);
      if (b < 4) {
        positions[*lights.begin()].insert(b);
      } else {
        EXPECT_EQ(*views.begin(), "dynamic");
      }
    }
    // Every condition exactly once.
    std::set<std::string> cells;
    for (const Trial& t : s.trials) cells.insert(t.condition.describe());
    EXPECT_EQ(cells.size(), 120u);
  }
  for (const auto& [lighting, pos] : positions) EXPECT_EQ(pos.size(), 4u) << lighting << " is not in every position";
  // The same seed gives the same order; another seed shuffles within blocks.
  const Schedule a = make_schedule(*p, 1, 99), b = make_schedule(*p, 1, 99), c = make_schedule(*p, 1, 100);
  for (size_t i = 0; i < 120; ++i) EXPECT_EQ(a.trials[i].condition, b.trials[i].condition);
  int differ = 0;
  for (size_t i = 0; i < 120; ++i) {
    differ += a.trials[i].condition == c.trials[i].condition ? 0 : 1;
    EXPECT_EQ(a.trials[i].block, c.trials[i].block);
    EXPECT_EQ(a.trials[i].condition.lighting, c.trials[i].condition.lighting);
  }
  EXPECT_GT(differ, 60);
}

TEST(Schedule, SplitMixIsTheKnownSequence) {
  // splitmix64's published reference outputs for seed 0.
  SplitMix64 r{0};
  EXPECT_EQ(r.next(), 0xe220a8397b1dcdafull);
  EXPECT_EQ(r.next(), 0x6e789e6aa1b965f4ull);
}

TEST(Store, SchemaWalAndNoDuplicates) {
  TempDir dir;
  const Protocol p = tiny();
  Result<std::unique_ptr<Store>> st = Store::open(dir / "s.db");
  ASSERT_TRUE(st.ok()) << st.error().message;
  Result<SessionRecord> rec = (*st)->open_session(p, "p1", "headless", false);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  EXPECT_EQ(rec->schedule.trials.size(), 12u);
  ASSERT_TRUE((*st)->record(rating_response(rec->id, 3, 4, 500.0)).ok());
  Status again = (*st)->record(rating_response(rec->id, 3, 5, 500.0));
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message.find("never overwritten"), std::string::npos);

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "s.db").c_str(), &db), SQLITE_OK);
  auto one = [&](const char* sql) {
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(db, sql, -1, &s, nullptr);
    std::string v = sqlite3_step(s) == SQLITE_ROW ? reinterpret_cast<const char*>(sqlite3_column_text(s, 0)) : "";
    sqlite3_finalize(s);
    return v;
  };
  EXPECT_EQ(one("PRAGMA user_version"), std::to_string(kSchemaVersion));
  EXPECT_EQ(one("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(one("SELECT rating FROM response WHERE trial_index = 3"), "4");
  EXPECT_EQ(one("SELECT protocol_hash = (SELECT hash FROM protocol) FROM response"), "1");
  EXPECT_EQ(one("SELECT app_version FROM response"), "0.1.0");
  EXPECT_NE(sqlite3_exec(db, "UPDATE response SET rating = 0", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_NE(sqlite3_exec(db, "DELETE FROM response", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_EQ(one("SELECT rating FROM response WHERE trial_index = 3"), "4");
  sqlite3_close(db);
}

TEST(Store, ResumesWithTheSameScheduleAndRefusesFinishedSessions) {
  TempDir dir;
  const Protocol p = tiny();
  std::vector<Trial> first;
  int64_t id = 0;
  {
    auto st = Store::open(dir / "s.db");
    ASSERT_TRUE(st.ok());
    auto rec = (*st)->open_session(p, "p1", "headless", false);
    ASSERT_TRUE(rec.ok());
    first = rec->schedule.trials;
    id = rec->id;
    for (int i : {0, 1, 2, 4}) ASSERT_TRUE((*st)->record(rating_response(id, i, 3, -1)).ok());
  }
  auto st = Store::open(dir / "s.db");
  ASSERT_TRUE(st.ok());
  auto rec = (*st)->open_session(p, "p1", "headless", false);
  ASSERT_TRUE(rec.ok());
  EXPECT_EQ(rec->id, id);
  EXPECT_EQ(rec->answered, (std::set<int>{0, 1, 2, 4}));
  EXPECT_EQ(rec->next_trial(), 3);
  ASSERT_EQ(rec->schedule.trials.size(), first.size());
  for (size_t i = 0; i < first.size(); ++i) EXPECT_EQ(rec->schedule.trials[i].condition, first[i].condition);

  ASSERT_TRUE((*st)->set_status(id, "finished").ok());
  auto again = (*st)->open_session(p, "p1", "headless", false);
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message.find("a rerun runs it again"), std::string::npos) << again.error().message;
  EXPECT_EQ(again.error().setting, "rerun");
  auto rerun = (*st)->open_session(p, "p1", "headless", true);
  ASSERT_TRUE(rerun.ok());
  EXPECT_EQ(rerun->number, 2);
  EXPECT_NE(rerun->id, id);
  EXPECT_EQ(rerun->schedule.latin_row, rec->schedule.latin_row);
  EXPECT_TRUE(rerun->answered.empty());
  // The next participant gets the next Latin-square row.
  auto p2 = (*st)->open_session(p, "p2", "headless", false);
  ASSERT_TRUE(p2.ok());
  EXPECT_EQ(p2->schedule.latin_row, 1);
}

TEST(Store, MigratesAVersion1DatabaseKeepingItsResponses) {
  TempDir dir;
  const Protocol p = tiny();
  // Then the protocol hash was FNV-1a of the text (16 hex digits); the v3 migration makes it SHA-256.
  const std::string old_hash = fnv1a_hex(p.text);
  {
    // A database exactly as schema 1 left it, with a session, its schedule and two responses.
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open((dir / "old.db").c_str(), &raw), SQLITE_OK);
    const Schedule sched = make_schedule(p, 0, 7);
    std::string quoted_text;
    for (char c : p.text) quoted_text += c == '\'' ? std::string("''") : std::string(1, c);
    std::string sql = std::string(schema_migration(0)) + "PRAGMA user_version = 1;" +
                      "INSERT INTO protocol VALUES (1, '" + old_hash + "', 'tiny', '2', '" + quoted_text + "', 'then');" +
                      "INSERT INTO participant VALUES ('p1', 'then');" +
                      "INSERT INTO session VALUES (1, 'p1', 1, 1, 'headless', 'running', '0.0.9', '0000000000000007', 0, 'then', NULL);";
    for (const Trial& t : sched.trials)
      sql += "INSERT INTO trial VALUES (1, " + std::to_string(t.index) + ", " + std::to_string(t.block) + ", 0, '" +
             t.condition.geometry + "', '" + t.condition.texture + "', '" + t.condition.lighting + "', '" +
             t.condition.area + "', '" + t.condition.view + "');";
    sql += "INSERT INTO response VALUES (1, 1, 0, 5, 900, NULL, 'then', '" + old_hash + "', '0.0.9');";
    sql += "INSERT INTO response VALUES (2, 1, 1, 2, 900, NULL, 'then', '" + old_hash + "', '0.0.9');";
    char* err = nullptr;
    ASSERT_EQ(sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
    sqlite3_close(raw);
  }
  auto st = Store::open(dir / "old.db");  // migrates to kSchemaVersion
  ASSERT_TRUE(st.ok()) << st.error().message;
  EXPECT_EQ(*(*st)->count_responses(), 2);
  auto rec = (*st)->open_session(p, "p1", "headless", false);  // resumes across the migration
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  EXPECT_EQ(rec->answered, (std::set<int>{0, 1}));
  ASSERT_TRUE((*st)->record(rating_response(rec->id, 2, 6, -1)).ok());
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "old.db").c_str(), &db), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "SELECT COUNT(*), (SELECT user_version FROM pragma_user_version) FROM response WHERE condition_id IS NOT NULL",
                     -1, &s, nullptr);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(s, 0), 3);  // the two old ones got their condition, the new one too
  EXPECT_EQ(sqlite3_column_int(s, 1), kSchemaVersion);
  sqlite3_finalize(s);
  // The protocol is now known by the SHA-256 of its text (sha256sum's digest); each old response
  // keeps the hash it was stored with.
  EXPECT_EQ(p.hash, sha256_hex(p.text));
  sqlite3_prepare_v2(db, "SELECT p.hash, (SELECT protocol_hash FROM response WHERE id = 1) FROM protocol p", -1, &s, nullptr);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)), p.hash);
  EXPECT_EQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 1)), old_hash);
  sqlite3_finalize(s);
  EXPECT_NE(sqlite3_exec(db, "UPDATE response SET rating = 0", nullptr, nullptr, nullptr), SQLITE_OK);  // still guarded
  sqlite3_close(db);
}

TEST(Store, MigratesAVersion3DatabaseToAnyDesignKeepingEveryRow) {
  TempDir dir;
  const Protocol p = tiny();
  {
    // Schema 3 as it was: conditions of five fixed factors, integer ratings.
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open((dir / "v3.db").c_str(), &raw), SQLITE_OK);
    std::string quoted_text;
    for (char c : p.text) quoted_text += c == '\'' ? std::string("''") : std::string(1, c);
    std::string sql = std::string(schema_migration(0)) + schema_migration(1) + "PRAGMA user_version = 3;" +
                      "INSERT INTO protocol VALUES (1, '" + p.hash + "', 'tiny', '2', '" + quoted_text + "', 'then');" +
                      "INSERT INTO participant VALUES ('p1', 'then');" +
                      "INSERT INTO session VALUES (1, 'p1', 1, 1, 'gui', 'running', '0.0.9', '0000000000000007', 0, 'then', NULL);";
    const Schedule sched = make_schedule(p, 0, 7);
    for (const Trial& t : sched.trials) {
      const Condition& c = t.condition;
      sql += "INSERT OR IGNORE INTO condition (geometry, texture, lighting, area, view) VALUES ('" + c.geometry + "', '" +
             c.texture + "', '" + c.lighting + "', '" + c.area + "', '" + c.view + "');";
      sql += "INSERT INTO trial SELECT 1, " + std::to_string(t.index) + ", " + std::to_string(t.block) + ", 0, '" + c.geometry +
             "', '" + c.texture + "', '" + c.lighting + "', '" + c.area + "', '" + c.view + "', id FROM condition WHERE geometry = '" +
             c.geometry + "' AND texture = '" + c.texture + "' AND lighting = '" + c.lighting + "' AND area = '" + c.area +
             "' AND view = '" + c.view + "';";
    }
    for (int i = 0; i < 3; ++i)
      sql += "INSERT INTO response (session_id, trial_index, rating, rt_ms, shown_at, answered_at, protocol_hash, app_version, "
             "condition_id) SELECT 1, " + std::to_string(i) + ", " + std::to_string(i + 2) +
             ", 700, NULL, 'then', '" + p.hash + "', '0.0.9', condition_id FROM trial WHERE trial_index = " + std::to_string(i) + ";";
    char* err = nullptr;
    ASSERT_EQ(sqlite3_exec(raw, sql.c_str(), nullptr, nullptr, &err), SQLITE_OK) << (err ? err : "");
    sqlite3_close(raw);
  }
  auto st = Store::open(dir / "v3.db");
  ASSERT_TRUE(st.ok()) << st.error().message;
  EXPECT_EQ(*(*st)->count_responses(), 3);
  // Every condition keeps its five factors as its key; the session resumes on the stored schedule.
  auto rec = (*st)->open_session(p, "p1", "gui", false);
  ASSERT_TRUE(rec.ok()) << rec.error().message;
  EXPECT_EQ(rec->answered, (std::set<int>{0, 1, 2}));
  const Schedule sched = make_schedule(p, 0, 7);
  ASSERT_EQ(rec->schedule.trials.size(), sched.trials.size());
  for (size_t i = 0; i < sched.trials.size(); ++i) EXPECT_EQ(rec->schedule.trials[i].condition, sched.trials[i].condition);
  auto ratings = (*st)->ratings(p.hash);
  ASSERT_TRUE(ratings.ok());
  ASSERT_EQ(ratings->size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ((*ratings)[size_t(i)].rating, i + 2);
    EXPECT_EQ((*ratings)[size_t(i)].value, double(i + 2));  // the rating is the value too
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open((dir / "v3.db").c_str(), &db), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "SELECT factors FROM condition c JOIN trial t ON t.condition_id = c.id WHERE t.trial_index = 0", -1, &s,
                     nullptr);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  EXPECT_EQ(reinterpret_cast<const char*>(sqlite3_column_text(s, 0)), sched.trials[0].condition.key());
  sqlite3_finalize(s);
  EXPECT_NE(sqlite3_exec(db, "DELETE FROM response", nullptr, nullptr, nullptr), SQLITE_OK);  // still guarded
  EXPECT_NE(sqlite3_exec(db, "UPDATE response SET value = 0", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
}

TEST(Store, AFullDatabaseIsReportedBeforeTheFirstTrial) {
  // The smallest database that holds the schema: the session and its schedule cannot fit.
  TempDir dir;
  Result<std::unique_ptr<Store>> st = Error::runtime("");
  long pages = 4;
  for (; pages < 200; ++pages) {
    for (const char* f : {"full.db", "full.db-wal", "full.db-shm"}) std::filesystem::remove(dir / f);
    st = Store::open(dir / "full.db", {.max_pages = pages});
    if (st.ok()) break;
    EXPECT_NE(st.error().message.find("full"), std::string::npos) << st.error().message;  // refused at open
  }
  ASSERT_TRUE(st.ok()) << "the schema needs more than 200 pages?";
  SCOPED_TRACE("database limited to " + std::to_string(pages) + " pages");
  Result<Protocol> p = load_protocol(kShipped);
  auto rec = (*st)->open_session(*p, "p1", "headless", false);  // the schedule does not fit
  ASSERT_FALSE(rec.ok());
  EXPECT_NE(rec.error().message.find("full"), std::string::npos) << rec.error().message;
  EXPECT_EQ(rec.error().exit_code(), 1);
}

// One participant's session of `p` in `db`, from its start or where it stopped, to the end or
// the first failure: the store's message then ("" when it finished). Trial i is rated i % 7;
// every trial whose rating the store acknowledged goes into `acknowledged`.
std::string run_session(const Protocol& p, const std::filesystem::path& db, StoreFaults* faults,
                        std::set<int>& acknowledged) {
  auto st = Store::open(db, {.faults = faults});
  if (!st.ok()) return st.error().message;
  auto rec = (*st)->open_session(p, "p1", "headless", false);
  if (!rec.ok()) return rec.error().message;
  SessionRunner run(p, **st, *rec);
  for (int guard = 0; guard < 1000; ++guard) {
    if (run.stage() == Stage::Finished) return "";
    if (run.stage() == Stage::Trial) {
      const int index = run.current()->index;
      if (Status s = run.rate(index % 7); !s) return s.error().message;
      acknowledged.insert(index);
    } else if (Status s = run.next(); !s) {
      return s.error().message;
    }
  }
  return "the session did not end";
}

TEST(StoreFaults, EveryWriteSyncAndLockFailedInTurnLosesNothingAndTheSessionResumes) {
  // For each kind, a fault-free session counts its writes, syncs and locks (database, WAL and
  // WAL index, open to close); then for every N, a fresh session whose N-th one fails stops with
  // a message naming the database, a second run without faults resumes it to the end, and the
  // database then holds every trial's rating exactly once, with every acknowledged one.
  const Protocol p = tiny();
  const size_t trials = make_schedule(p, 0, 1).trials.size();
  long injected = 0, recovered = 0;
  for (const auto kind : {StoreFaults::Kind::Write, StoreFaults::Kind::Sync, StoreFaults::Kind::Lock}) {
    const char* kind_name = kind == StoreFaults::Kind::Write ? "write" : kind == StoreFaults::Kind::Sync ? "sync" : "lock";
    long total = 0;
    {
      TempDir dir;
      StoreFaults count{kind, 0};
      std::set<int> acknowledged;
      ASSERT_EQ(run_session(p, dir / "s.db", &count, acknowledged), "");
      ASSERT_EQ(acknowledged.size(), trials);
      total = count.seen;
    }
    ASSERT_GT(total, long(trials)) << kind_name;  // at least one per committed response
    for (long at = 1; at <= total; ++at) {
      SCOPED_TRACE(std::string(kind_name) + " " + std::to_string(at) + " of " + std::to_string(total) + " fails");
      TempDir dir;
      const std::filesystem::path db = dir / "s.db";
      StoreFaults fault{kind, at};
      std::set<int> acknowledged;
      const std::string message = run_session(p, db, &fault, acknowledged);
      ASSERT_TRUE(fault.fired);
      ++injected;
      std::set<int> resumed;
      if (message.empty()) {
        // The fault did not reach the session: SQLite redid the call or did not need it (at the
        // database's creation, a read lock, the checkpoint at the close after the last commit).
        ++recovered;
        EXPECT_EQ(acknowledged.size(), trials);
      } else {
        EXPECT_NE(message.find(db.string()), std::string::npos) << message;
        EXPECT_NE(message.find("disk"), std::string::npos) << message;
        ASSERT_EQ(run_session(p, db, nullptr, resumed), "") << "after: " << message;
      }
      sqlite3* h = nullptr;
      ASSERT_EQ(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
      sqlite3_stmt* q = nullptr;
      ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT trial_index, rating FROM response", -1, &q, nullptr), SQLITE_OK);
      std::map<int, int> count_of;
      while (sqlite3_step(q) == SQLITE_ROW) {
        const int index = sqlite3_column_int(q, 0);
        ++count_of[index];
        EXPECT_EQ(sqlite3_column_int(q, 1), index % 7) << "trial " << index;
      }
      sqlite3_finalize(q);
      ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT COUNT(*) FROM session WHERE status = 'finished'", -1, &q, nullptr), SQLITE_OK);
      ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
      EXPECT_EQ(sqlite3_column_int(q, 0), 1);
      sqlite3_finalize(q);
      sqlite3_close(h);
      EXPECT_EQ(count_of.size(), trials);
      for (const auto& [index, n] : count_of) EXPECT_EQ(n, 1) << "trial " << index;
      for (int index : acknowledged) EXPECT_EQ(count_of.count(index), 1u) << "acknowledged trial " << index << " lost";
      for (int index : resumed) EXPECT_EQ(acknowledged.count(index), 0u) << "trial " << index << " asked twice";
      if (HasFailure()) return;
    }
  }
  std::printf("%ld faults injected, each survived (%ld recovered by SQLite itself)\n", injected, recovered);
}

// Store::open of `db` by a user the file's mode keeps from writing it: this process when it is
// not root, else a child that drops to "nobody" (uid 65534; root writes through any mode). The
// open's error message, or "" when it opened; nullopt when no such user could be had.
std::optional<std::string> open_without_write_permission(const std::filesystem::path& db) {
  std::filesystem::permissions(db, std::filesystem::perms::owner_read | std::filesystem::perms::group_read |
                                       std::filesystem::perms::others_read);
  if (::geteuid() != 0) {
    auto st = Store::open(db);
    return st.ok() ? std::string() : st.error().message;
  }
  int fd[2];
  if (::pipe(fd) != 0) return std::nullopt;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fd[0]);
    if (::setgid(65534) != 0 || ::setuid(65534) != 0) _exit(3);
    auto st = Store::open(db);
    const std::string m = st.ok() ? std::string() : st.error().message;
    const ssize_t w = ::write(fd[1], m.data(), m.size());
    _exit(w == ssize_t(m.size()) ? 0 : 4);
  }
  ::close(fd[1]);
  std::string msg;
  char buf[512];
  for (ssize_t n; (n = ::read(fd[0], buf, sizeof buf)) > 0;) msg.append(buf, size_t(n));
  ::close(fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return std::nullopt;
  return msg;
}

TEST(Store, AReadOnlyDatabaseIsRefusedAtOpen) {
  TempDir dir;
  // A folder that does not exist: refused, named.
  auto missing = Store::open(dir / "no/such/folder/x.db");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("does not exist"), std::string::npos) << missing.error().message;
  EXPECT_NE(missing.error().message.find("x.db"), std::string::npos) << missing.error().message;
  // A database file its user may read but not write: refused at open, before any session.
  std::filesystem::permissions(dir.path(), std::filesystem::perms::all);  // others may enter and look
  { ASSERT_TRUE(Store::open(dir / "ro.db").ok()); }
  const std::optional<std::string> msg = open_without_write_permission(dir / "ro.db");
  std::filesystem::permissions(dir / "ro.db", std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  if (!msg) {
    if (test::data_required()) FAIL() << "could not open the database as a user without write permission";
    GTEST_SKIP() << "no unprivileged user to open the database as";
  }
  EXPECT_NE(msg->find("read-only"), std::string::npos) << *msg;
  EXPECT_NE(msg->find("ro.db"), std::string::npos) << *msg;
}

TEST(SessionRunner, TheTrainingScreenGivesTheDefinitionAndEveryReference) {
  TempDir dir;
  Result<Protocol> p = load_protocol(kShipped);
  ASSERT_TRUE(p.ok());
  auto st = Store::open(dir / "s.db");
  ASSERT_TRUE(st.ok());
  auto rec = (*st)->open_session(*p, "p1", "gui", false);
  ASSERT_TRUE(rec.ok());
  SessionRunner run(*p, **st, *rec);
  ASSERT_TRUE(run.next().ok());
  ASSERT_TRUE(run.next().ok());
  ASSERT_EQ(run.stage(), Stage::Training);
  const std::string text = run.screen().participant_text;
  EXPECT_EQ(text.rfind(p->definition, 0), 0u);  // the definition first
  for (int level = 0; level <= 6; ++level)
    EXPECT_NE(text.find("(reference sample: reference-density-" + std::to_string(level)), std::string::npos) << level;
}

TEST(SessionRunner, StagesBreaksPauseAbortAndResume) {
  TempDir dir;
  const Protocol p = tiny();
  auto st = Store::open(dir / "s.db");
  ASSERT_TRUE(st.ok());
  auto rec = (*st)->open_session(p, "p1", "gui", false);
  ASSERT_TRUE(rec.ok());
  SessionRunner run(p, **st, *rec);
  EXPECT_EQ(run.stage(), Stage::Welcome);
  EXPECT_FALSE(run.rate(3).ok());  // no rating outside a trial
  ASSERT_TRUE(run.next().ok());
  EXPECT_EQ(run.stage(), Stage::Instructions);
  EXPECT_EQ(run.screen().participant_text, "Rate.");
  ASSERT_TRUE(run.next().ok());
  EXPECT_EQ(run.stage(), Stage::Training);
  ASSERT_TRUE(run.next().ok());
  ASSERT_EQ(run.stage(), Stage::Trial);
  EXPECT_NE(run.screen().experimenter_text.find("Place sample " + run.current()->condition.geometry), std::string::npos);
  EXPECT_FALSE(run.rate(7).ok());  // off the scale
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(run.rate(i).ok());
  EXPECT_EQ(run.stage(), Stage::Break);  // break_every = 5
  ASSERT_TRUE(run.next().ok());
  run.pause();
  EXPECT_EQ(run.stage(), Stage::Paused);
  EXPECT_FALSE(run.rate(1).ok());
  run.resume();
  ASSERT_TRUE(run.rate(6).ok());
  ASSERT_TRUE(run.abort().ok());
  EXPECT_EQ(run.stage(), Stage::Aborted);
  EXPECT_EQ(*(*st)->count_responses(), 6);

  auto again = (*st)->open_session(p, "p1", "gui", false);  // an aborted session resumes
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->answered.size(), 6u);
  SessionRunner run2(p, **st, *again);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(run2.next().ok());
  int guard = 0;
  while (run2.stage() != Stage::Finished && guard++ < 100) {
    if (run2.stage() == Stage::Break) ASSERT_TRUE(run2.next().ok());
    else ASSERT_TRUE(run2.rate(2).ok());
  }
  EXPECT_EQ(run2.stage(), Stage::Finished);
  EXPECT_EQ(*(*st)->count_responses(), 12);
  EXPECT_FALSE((*st)->open_session(p, "p1", "gui", false).ok());
}

TEST(SimulatedObserver, DeterministicOnTheScaleAndSensitiveToTexture) {
  Result<Protocol> p = load_protocol(kShipped);
  const Schedule s = make_schedule(*p, 0, 5);
  double none = 0, tex = 0;
  int nn = 0, nt = 0;
  for (const Trial& t : s.trials) {
    const int r = simulated_rating(*p, t, 42);
    EXPECT_EQ(r, simulated_rating(*p, t, 42));
    EXPECT_TRUE(p->valid_rating(r));
    if (t.condition.texture == "none") {
      none += r;
      ++nn;
    } else {
      tex += r;
      ++nt;
    }
  }
  EXPECT_GT(tex / nt, none / nn);
}

TEST(SimulatedObserver, SimulatedSessionsGiveThePapersCellMeansAndSpread) {
  // 400 simulated participants on the shipped protocol: in each of its 120 conditions the mean
  // rating is the paper's (Table 1 for the 96 fixed-view cells, Table 4's per-geometry value for
  // the dynamic ones) within 0.15 (three standard errors of a mean of 400 ratings of SD about 1),
  // 0.05 on average; the cell means spread across the fixed cells as the paper's do (SD 0.648,
  // within 0.05); and a rating's spread about its cell mean is that of the stated model (bias SD
  // 0.5, trial SD 0.9, censored at 0: between 0.6 and 1.03).
  Result<Protocol> p = load_protocol(kShipped);
  ASSERT_TRUE(p.ok());
  const Schedule s = make_schedule(*p, 0, 5);
  ASSERT_EQ(s.trials.size(), 120u);
  EXPECT_DOUBLE_EQ(paper_cell_mean({"dragon", "texture1", "top", "whole", "fixed"}), 2.4);
  EXPECT_DOUBLE_EQ(paper_cell_mean({"armadillo", "texture2", "back", "whole", "fixed"}), 0.3);
  EXPECT_DOUBLE_EQ(paper_cell_mean({"bunny", "none", "diffused", "local", "dynamic"}), 1.13);
  EXPECT_LT(paper_cell_mean({"teapot", "none", "top", "whole", "fixed"}), 0.0);
  constexpr int kObservers = 400;
  double abs_err = 0, worst = 0, sd_sum = 0;
  std::vector<double> fixed_means, paper_fixed;
  for (const Trial& t : s.trials) {
    double sum = 0, sum2 = 0;
    for (int o = 0; o < kObservers; ++o) {
      const int r = simulated_rating(*p, t, mix64(uint64_t(o) + 1));
      sum += r;
      sum2 += double(r) * r;
    }
    const double mean = sum / kObservers, paper = paper_cell_mean(t.condition);
    ASSERT_GE(paper, 0.0) << t.condition.describe();
    abs_err += std::abs(mean - paper);
    worst = std::max(worst, std::abs(mean - paper));
    EXPECT_NEAR(mean, paper, 0.15) << t.condition.describe();
    sd_sum += std::sqrt(std::max(0.0, sum2 / kObservers - mean * mean));
    if (t.condition.view == "fixed") {
      fixed_means.push_back(mean);
      paper_fixed.push_back(paper);
    }
  }
  EXPECT_LT(abs_err / double(s.trials.size()), 0.05);
  auto sd = [](const std::vector<double>& v) {
    double m = 0, m2 = 0;
    for (double x : v) m += x, m2 += x * x;
    m /= double(v.size());
    return std::sqrt(m2 / double(v.size()) - m * m);
  };
  ASSERT_EQ(fixed_means.size(), 96u);
  EXPECT_NEAR(sd(paper_fixed), 0.648, 0.001);
  EXPECT_NEAR(sd(fixed_means), sd(paper_fixed), 0.05);
  const double within = sd_sum / double(s.trials.size());
  EXPECT_GT(within, 0.6);
  EXPECT_LT(within, 1.03);
  std::printf("simulated cell means: mean |error| %.3f, worst %.3f; spread across cells %.3f (paper %.3f); within %.2f\n",
              abs_err / double(s.trials.size()), worst, sd(fixed_means), sd(paper_fixed), within);
}

TEST(Import, RefusesTheWholeFileWithLineNumbers) {
  TempDir dir;
  const Protocol p = tiny();
  write_file(dir / "bad.csv",
             "participant,geometry,texture,lighting,area,view,rating\n"
             "p1,bunny,none,diffused,whole,fixed,3\n"
             "p1,teapot,none,diffused,whole,fixed,3\n"
             "p1,bunny,none,back,whole,fixed,9\n"
             "p1,bunny,none,back,whole,dynamic,2\n"
             "p1,bunny,none,diffused,whole,fixed,4\n");
  Result<std::vector<Store::ImportRow>> r = read_responses(p, dir / "bad.csv");
  ASSERT_FALSE(r.ok());
  const std::string& m = r.error().message;
  EXPECT_NE(m.find("4 problem(s); nothing was imported"), std::string::npos) << m;
  EXPECT_NE(m.find("line 3: unknown geometry 'teapot'"), std::string::npos) << m;
  EXPECT_NE(m.find("line 4: rating '9' is not on the scale (0 to 6)"), std::string::npos) << m;
  EXPECT_NE(m.find("line 5: the condition bunny / none / back / whole / dynamic is not part of the protocol"),
            std::string::npos) << m;
  EXPECT_NE(m.find("line 6: participant 'p1' rates bunny / none / diffused / whole / fixed more often"),
            std::string::npos) << m;
  write_file(dir / "nohead.csv", "participant,geometry\np1,bunny\n");
  ASSERT_FALSE(read_responses(p, dir / "nohead.csv").ok());
}

TEST(Import, StoresAGoodFileOnceAndNeverOverwrites) {
  TempDir dir;
  const Protocol p = tiny();
  write_file(dir / "good.csv",
             "participant,geometry,texture,lighting,area,view,rating,rt_ms\r\n"
             "p7,bunny,none,diffused,whole,fixed,3,1200\r\n"
             "\"p7\",dragon,texture1,back,whole,fixed,5,\r\n"
             "p8,bunny,texture1,diffused,whole,dynamic,6,900\r\n");
  auto rows = read_responses(p, dir / "good.csv");
  ASSERT_TRUE(rows.ok()) << rows.error().message;
  auto st = Store::open(dir / "s.db");
  ASSERT_TRUE(st.ok());
  ASSERT_TRUE((*st)->import_rows(p, *rows, "good.csv").ok());
  EXPECT_EQ(*(*st)->count_responses(), 3);
  Status again = (*st)->import_rows(p, *rows, "good.csv");
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message.find("already has data"), std::string::npos);
  EXPECT_EQ(*(*st)->count_responses(), 3);
  auto ratings = (*st)->ratings(p.hash);
  ASSERT_TRUE(ratings.ok());
  ASSERT_EQ(ratings->size(), 3u);
  EXPECT_EQ((*ratings)[1].condition.geometry, "dragon");
  EXPECT_EQ((*ratings)[1].rating, 5);
}

}  // namespace
}  // namespace lucent::experiment
