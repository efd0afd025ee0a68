// Crash-safe storage of rating sessions in SQLite: a versioned schema (user_version with
// migrations), WAL with synchronous=FULL, foreign keys. A response is committed before the next
// trial is shown; no response is ever stored twice or overwritten. sqlite3 stays in store.cpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/result.h"
#include "experiment/protocol.h"
#include "experiment/schedule.h"

namespace lucent::experiment {

inline constexpr int kSchemaVersion = 4;

// Fault injection for tests, as SQLite's own tests do it: the store's files go through a VFS that
// counts every write, sync or lock (of the database, its WAL and its shared-memory index, from
// the open to the close) and fails the `at`-th one of `kind` with an I/O error.
struct StoreFaults {
  enum class Kind { Write, Sync, Lock };
  Kind kind = Kind::Write;
  long at = 0;         // 1: the first; 0: count, fail none
  long seen = 0;       // counted so far (kept by the store, read by the test)
  bool fired = false;  // the `at`-th came and failed
};

struct StoreOptions {
  // The database may not grow beyond this many pages, so writes past it fail as on a full
  // disk. 0: no limit.
  long max_pages = 0;
  // Owned by the caller, who keeps it alive until the store is closed; nullptr: no faults.
  StoreFaults* faults = nullptr;
};

// The SQL that takes a database from schema version v to v + 1 (for the migration tests).
const char* schema_migration(int v);

struct SessionRecord {
  int64_t id = 0;
  std::string participant;
  std::string kind;    // gui, headless, simulated, imported
  std::string status;  // running, finished, aborted
  int number = 1;      // 1 for the first session of this participant and protocol; more on --rerun
  Schedule schedule;
  std::set<int> answered;  // trial indices with a committed response

  // The first trial without a response, or -1 when every trial has one.
  int next_trial() const;
};

// One trial's answer, whatever the method: a rating (the rating scale), a value (a slider's
// position), a choice (the paired comparison's chosen level), or a matching's final parameters
// with the adjustment that led to them.
struct Response {
  int64_t session_id = 0;
  int trial_index = 0;
  std::optional<int> rating;
  std::optional<double> value;  // a rating's value too, when empty
  std::string choice;
  std::vector<std::pair<std::string, double>> parameters;
  struct Step {
    double t_ms = 0;             // since the trial's onset
    std::vector<double> values;  // the parameters, in `parameters`' order
  };
  std::vector<Step> trajectory;
  double rt_ms = -1.0;          // < 0: not measured (imported paper forms)
  std::string shown_at, answered_at;  // ISO 8601 UTC; empty: now
};

// A rating's response (the rating scale's).
inline Response rating_response(int64_t session_id, int trial_index, int rating, double rt_ms = -1.0) {
  Response r;
  r.session_id = session_id;
  r.trial_index = trial_index;
  r.rating = rating;
  r.rt_ms = rt_ms;
  return r;
}

// One stored response with its condition, for the tables.
struct RatingRow {
  std::string participant, session_status;
  Condition condition;
  int repetition = 0;
  int rating = 0;  // the rating (or the value rounded, for a slider)
  double value = 0;
  std::string choice, first, second;
};

// How a new session is made.
struct SessionOptions {
  bool rerun = false;
  std::optional<uint64_t> seed;
  // The Latin-square row; default: the number of earlier participants of the same kind (live:
  // gui and headless; simulated) with a first session of this protocol (imported ones never count).
  std::optional<int> latin_row;
  std::map<std::string, std::string> info;  // the participant form's fields (checked by the caller)
};

class Store {
 public:
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // Opens or creates the database and brings its schema to kSchemaVersion. A database that
  // cannot be written (read-only file or folder, full disk) is refused here, before any trial.
  static Result<std::unique_ptr<Store>> open(const std::filesystem::path& path, const StoreOptions& options = {});

  // The participant's session for this protocol: resumed when one is running (same schedule),
  // refused when the last one finished (unless `rerun`), created otherwise with the next Latin
  // square row and `seed` (or the default seed). Writes the protocol, participant, session and
  // schedule rows in one transaction.
  Result<SessionRecord> open_session(const Protocol& protocol, const std::string& participant, const std::string& kind,
                                     const SessionOptions& options);
  Result<SessionRecord> open_session(const Protocol& protocol, const std::string& participant, const std::string& kind,
                                     bool rerun, std::optional<uint64_t> seed = std::nullopt) {
    SessionOptions o;
    o.rerun = rerun;
    o.seed = seed;
    return open_session(protocol, participant, kind, o);
  }

  // Commits one response (durable when this returns). A second response for the same trial is
  // refused: nothing is overwritten.
  Status record(const Response& r);
  Status set_status(int64_t session_id, const std::string& status);  // finished / aborted / running
  // The participant form's fields, stored once (a field already stored keeps its first value),
  // and what is stored for this participant and protocol.
  Status record_info(const Protocol& protocol, const std::string& participant,
                     const std::map<std::string, std::string>& info);
  Result<std::map<std::string, std::string>> info(const Protocol& protocol, const std::string& participant) const;

  // Imports a whole file's rows for several participants in one transaction (all or nothing).
  struct ImportRow {
    std::string participant;
    Condition condition;
    int rating = 0;
    std::optional<int> trial;
    std::string timestamp;
    double rt_ms = -1.0;
    int line = 0;
    std::optional<double> value = std::nullopt;  // a slider's position (rating unused)
  };
  Status import_rows(const Protocol& protocol, const std::vector<ImportRow>& rows, const std::string& source);

  Result<std::vector<RatingRow>> ratings(const std::string& protocol_hash = "") const;
  Result<int64_t> count_responses(int64_t session_id = 0) const;
  std::string path() const { return path_; }

  struct Impl;

 private:
  explicit Store(std::unique_ptr<Impl> impl, std::string path);
  std::unique_ptr<Impl> impl_;
  std::string path_;
};

// Read-only queries of a session database, for the analysis: nothing here writes, and SQLite
// stays in store.cpp. Errors name the database and what was being read.
class StoreReader {
 public:
  ~StoreReader();
  StoreReader(const StoreReader&) = delete;
  StoreReader& operator=(const StoreReader&) = delete;
  static Result<std::unique_ptr<StoreReader>> open(const std::filesystem::path& path);

  struct StoredProtocol {
    std::string text, name, conditions_csv;
  };
  Result<std::vector<StoredProtocol>> protocols() const;
  struct SessionSummary {
    int64_t id = 0, number = 0, answered = 0, trials = 0, latin_row = 0;
    std::string participant, status, kind;
  };
  // The protocol's sessions, by participant and number.
  Result<std::vector<SessionSummary>> sessions(const std::string& protocol_hash) const;
  struct StoredCondition {
    int64_t id = 0;
    Condition condition;
  };
  Result<std::vector<StoredCondition>> conditions() const;
  struct CellSum {
    int64_t session_id = 0, condition_id = 0, count = 0;
    double sum = 0;
  };
  // Ratings summed per session and condition over the covering index (no join, no text keys).
  Result<std::vector<CellSum>> cell_sums(const std::string& protocol_hash, bool finished_only) const;
  // Every response of the protocol with its trial and session, as text ("NA" for NULL), in
  // participant, session and trial order; the columns are response_columns(protocol): the
  // session's, every factor, the response of each method, the timing.
  static std::vector<std::string> response_columns(const Protocol& protocol);
  Result<std::vector<std::vector<std::string>>> response_rows(const Protocol& protocol) const;
  // The full condition of every response, with its value, choice and order shown (paired).
  struct Answer {
    int64_t session_id = 0, response_id = 0;
    int trial_index = 0;
    Condition condition;
    std::optional<double> value;
    std::string choice, first, second;
  };
  Result<std::vector<Answer>> answers(const std::string& protocol_hash) const;
  // A matching's final parameters by response id.
  Result<std::map<int64_t, std::map<std::string, double>>> parameters(const std::string& protocol_hash) const;
  // The adjustment steps of a session's trial, in order (t_ms, "name=value;...").
  Result<std::vector<std::pair<double, std::string>>> adjustment(int64_t session_id, int trial_index) const;
  // The participant form's fields: participant -> field -> value.
  Result<std::map<std::string, std::map<std::string, std::string>>> participant_info(const std::string& protocol_hash) const;

  struct Impl;

 private:
  explicit StoreReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The Latin-square row of a participant's number (the ID's last digits, from 1: "P07" -> 6).
Result<int> latin_row_for(const std::string& participant);

// Now, as ISO 8601 UTC with milliseconds.
std::string utc_now();

}  // namespace lucent::experiment
