#include "experiment/store.h"
#include "core/platform.h"

#include <sqlite3.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <algorithm>
#include <map>

#include "core/sha256.h"
#include "core/version.h"

namespace lucent::experiment {

std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const int ms = int(std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[96];  // room for any int, so that -Wformat-truncation can prove it fits
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  return buf;
}

int SessionRecord::next_trial() const {
  for (const Trial& t : schedule.trials)
    if (!answered.count(t.index)) return t.index;
  return -1;
}

namespace {

// The schema, one entry per version: migrations[v] takes a database from version v to v + 1.
const char* const kMigrations[] = {
    R"(
CREATE TABLE protocol (
  id INTEGER PRIMARY KEY, hash TEXT NOT NULL UNIQUE, name TEXT NOT NULL, version TEXT NOT NULL,
  text TEXT NOT NULL, added_at TEXT NOT NULL);
CREATE TABLE participant (id TEXT PRIMARY KEY, created_at TEXT NOT NULL);
CREATE TABLE session (
  id INTEGER PRIMARY KEY,
  participant_id TEXT NOT NULL REFERENCES participant(id),
  protocol_id INTEGER NOT NULL REFERENCES protocol(id),
  number INTEGER NOT NULL,
  kind TEXT NOT NULL CHECK (kind IN ('gui', 'headless', 'simulated', 'imported')),
  status TEXT NOT NULL CHECK (status IN ('running', 'finished', 'aborted')),
  app_version TEXT NOT NULL, seed TEXT NOT NULL, latin_row INTEGER NOT NULL,
  started_at TEXT NOT NULL, ended_at TEXT,
  UNIQUE (participant_id, protocol_id, number));
CREATE TABLE trial (
  session_id INTEGER NOT NULL REFERENCES session(id), trial_index INTEGER NOT NULL,
  block INTEGER NOT NULL, repetition INTEGER NOT NULL,
  geometry TEXT NOT NULL, texture TEXT NOT NULL, lighting TEXT NOT NULL, area TEXT NOT NULL, view TEXT NOT NULL,
  PRIMARY KEY (session_id, trial_index));
CREATE TABLE response (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL, trial_index INTEGER NOT NULL,
  rating INTEGER NOT NULL, rt_ms REAL, shown_at TEXT, answered_at TEXT NOT NULL,
  protocol_hash TEXT NOT NULL, app_version TEXT NOT NULL,
  UNIQUE (session_id, trial_index),
  FOREIGN KEY (session_id, trial_index) REFERENCES trial(session_id, trial_index));
CREATE TRIGGER response_never_changes BEFORE UPDATE ON response
  BEGIN SELECT RAISE(ABORT, 'a stored response is never changed'); END;
CREATE TRIGGER response_never_deleted BEFORE DELETE ON response
  BEGIN SELECT RAISE(ABORT, 'a stored response is never deleted'); END;
CREATE INDEX trial_condition ON trial (geometry, texture, lighting, area, view);
CREATE INDEX session_participant ON session (participant_id, protocol_id);
)",
    // v2: conditions as integers, copied into each response, so that the tables of a million
    // responses group over one covering index instead of joins and text keys.
    R"(
CREATE TABLE condition (
  id INTEGER PRIMARY KEY,
  geometry TEXT NOT NULL, texture TEXT NOT NULL, lighting TEXT NOT NULL, area TEXT NOT NULL, view TEXT NOT NULL,
  UNIQUE (geometry, texture, lighting, area, view));
INSERT OR IGNORE INTO condition (geometry, texture, lighting, area, view)
  SELECT DISTINCT geometry, texture, lighting, area, view FROM trial;
ALTER TABLE trial ADD COLUMN condition_id INTEGER REFERENCES condition(id);
UPDATE trial SET condition_id = (SELECT c.id FROM condition c WHERE c.geometry = trial.geometry AND
  c.texture = trial.texture AND c.lighting = trial.lighting AND c.area = trial.area AND c.view = trial.view);
DROP TRIGGER response_never_changes;
ALTER TABLE response ADD COLUMN condition_id INTEGER REFERENCES condition(id);
UPDATE response SET condition_id = (SELECT t.condition_id FROM trial t
  WHERE t.session_id = response.session_id AND t.trial_index = response.trial_index);
CREATE TRIGGER response_never_changes BEFORE UPDATE ON response
  BEGIN SELECT RAISE(ABORT, 'a stored response is never changed'); END;
CREATE INDEX response_cell ON response (session_id, condition_id, rating);
)",
    // v3: the protocol hash is SHA-256 of the protocol's text (lucent_sha256, registered on open),
    // so that `sha256sum` on the protocol file finds its sessions. Each response keeps the hash it
    // was stored with (responses never change); the sessions reach the protocol by its id.
    R"(
UPDATE protocol SET hash = lucent_sha256(text);
)",
    // v4: any design and four response methods. A condition keeps every factor (its key,
    // "name=level;..."; the five role columns stay for the booth and the paper's tables); a
    // protocol keeps its conditions file; a trial of a paired comparison keeps which level came
    // first; a response holds a rating, a value (slider, and the rating again) or a choice, with
    // a matching's final parameters and its adjustment trajectory beside it; participants get
    // their form's fields. Run with foreign keys off (SQLite's table-rebuild procedure).
    R"(
CREATE TABLE condition_v4 (
  id INTEGER PRIMARY KEY,
  geometry TEXT NOT NULL, texture TEXT NOT NULL, lighting TEXT NOT NULL, area TEXT NOT NULL, view TEXT NOT NULL,
  factors TEXT NOT NULL UNIQUE);
INSERT INTO condition_v4 (id, geometry, texture, lighting, area, view, factors)
  SELECT id, geometry, texture, lighting, area, view, 'geometry=' || geometry || ';texture=' || texture ||
    ';lighting=' || lighting || ';area=' || area || ';view=' || view FROM condition;
DROP TABLE condition;
ALTER TABLE condition_v4 RENAME TO condition;
ALTER TABLE protocol ADD COLUMN conditions_csv TEXT NOT NULL DEFAULT '';
ALTER TABLE trial ADD COLUMN first_level TEXT;
ALTER TABLE trial ADD COLUMN second_level TEXT;
DROP TRIGGER response_never_changes;
DROP TRIGGER response_never_deleted;
DROP INDEX response_cell;
CREATE TABLE response_v4 (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL, trial_index INTEGER NOT NULL,
  rating INTEGER, value REAL, choice TEXT,
  rt_ms REAL, shown_at TEXT, answered_at TEXT NOT NULL,
  protocol_hash TEXT NOT NULL, app_version TEXT NOT NULL,
  condition_id INTEGER REFERENCES condition(id),
  UNIQUE (session_id, trial_index),
  FOREIGN KEY (session_id, trial_index) REFERENCES trial(session_id, trial_index),
  CHECK (rating IS NOT NULL OR value IS NOT NULL OR choice IS NOT NULL));
INSERT INTO response_v4 (id, session_id, trial_index, rating, value, choice, rt_ms, shown_at, answered_at, protocol_hash,
  app_version, condition_id)
  SELECT id, session_id, trial_index, rating, rating, NULL, rt_ms, shown_at, answered_at, protocol_hash, app_version,
    condition_id FROM response;
DROP TABLE response;
ALTER TABLE response_v4 RENAME TO response;
CREATE TRIGGER response_never_changes BEFORE UPDATE ON response
  BEGIN SELECT RAISE(ABORT, 'a stored response is never changed'); END;
CREATE TRIGGER response_never_deleted BEFORE DELETE ON response
  BEGIN SELECT RAISE(ABORT, 'a stored response is never deleted'); END;
CREATE INDEX response_cell ON response (session_id, condition_id, value);
CREATE TABLE response_parameter (
  response_id INTEGER NOT NULL REFERENCES response(id), name TEXT NOT NULL, value REAL NOT NULL,
  PRIMARY KEY (response_id, name));
CREATE TABLE adjustment (
  session_id INTEGER NOT NULL, trial_index INTEGER NOT NULL, step INTEGER NOT NULL, t_ms REAL NOT NULL,
  parameters TEXT NOT NULL,
  PRIMARY KEY (session_id, trial_index, step),
  FOREIGN KEY (session_id, trial_index) REFERENCES trial(session_id, trial_index));
CREATE TRIGGER response_parameter_never_changes BEFORE UPDATE ON response_parameter
  BEGIN SELECT RAISE(ABORT, 'a stored response is never changed'); END;
CREATE TRIGGER adjustment_never_changes BEFORE UPDATE ON adjustment
  BEGIN SELECT RAISE(ABORT, 'a stored response is never changed'); END;
CREATE TABLE participant_info (
  participant_id TEXT NOT NULL REFERENCES participant(id), protocol_id INTEGER NOT NULL REFERENCES protocol(id),
  field TEXT NOT NULL, value TEXT NOT NULL, recorded_at TEXT NOT NULL,
  PRIMARY KEY (participant_id, protocol_id, field));
)",
};
static_assert(sizeof(kMigrations) / sizeof(kMigrations[0]) == kSchemaVersion);

// Test-only fault injection, read once: SIGKILL inside the k-th record() (after the INSERT,
// before the COMMIT), or right after the k-th commit.
long env_long(const char* name) {
  const char* v = std::getenv(name);
  return v ? std::atol(v) : 0;
}
const long kKillAt = env_long("LUCENT_FAULT_KILL_AT");
const long kKillAfter = env_long("LUCENT_FAULT_KILL_AFTER");

// lucent_sha256(text): SHA-256 of a text value, hex, for the v3 migration.
void sql_sha256(sqlite3_context* ctx, int, sqlite3_value** argv) {
  const auto* p = sqlite3_value_text(argv[0]);
  const int n = sqlite3_value_bytes(argv[0]);
  const std::string h = Sha256().add(p, size_t(n)).hex();
  sqlite3_result_text(ctx, h.c_str(), int(h.size()), SQLITE_TRANSIENT);
}

// The fault-injecting VFS: the default VFS's methods, with xOpen wrapping each file so that its
// writes, syncs and locks are counted and the chosen one fails (StoreFaults). One per store.
struct FaultVfs {
  sqlite3_vfs vfs;  // first, so that a sqlite3_vfs* is a FaultVfs*
  sqlite3_vfs* real = nullptr;
  StoreFaults* faults = nullptr;
  std::string name;
};

struct FaultFile {
  sqlite3_file base;  // first, as SQLite requires
  StoreFaults* faults;
  sqlite3_file* real;  // the default VFS's file, in the bytes right after this struct
};

// True when this call is the one to fail.
bool fault_now(sqlite3_file* f, StoreFaults::Kind kind) {
  StoreFaults* faults = reinterpret_cast<FaultFile*>(f)->faults;
  if (faults->kind != kind) return false;
  ++faults->seen;
  if (faults->at <= 0 || faults->seen != faults->at) return false;
  faults->fired = true;
  return true;
}
sqlite3_file* real_file(sqlite3_file* f) { return reinterpret_cast<FaultFile*>(f)->real; }

int fault_close(sqlite3_file* f) { return real_file(f)->pMethods->xClose(real_file(f)); }
int fault_read(sqlite3_file* f, void* b, int n, sqlite3_int64 o) { return real_file(f)->pMethods->xRead(real_file(f), b, n, o); }
int fault_write(sqlite3_file* f, const void* b, int n, sqlite3_int64 o) {
  if (fault_now(f, StoreFaults::Kind::Write)) return SQLITE_IOERR_WRITE;
  return real_file(f)->pMethods->xWrite(real_file(f), b, n, o);
}
int fault_truncate(sqlite3_file* f, sqlite3_int64 size) { return real_file(f)->pMethods->xTruncate(real_file(f), size); }
int fault_sync(sqlite3_file* f, int flags) {
  if (fault_now(f, StoreFaults::Kind::Sync)) return SQLITE_IOERR_FSYNC;
  return real_file(f)->pMethods->xSync(real_file(f), flags);
}
int fault_size(sqlite3_file* f, sqlite3_int64* size) { return real_file(f)->pMethods->xFileSize(real_file(f), size); }
int fault_lock(sqlite3_file* f, int level) {
  if (fault_now(f, StoreFaults::Kind::Lock)) return SQLITE_IOERR_LOCK;
  return real_file(f)->pMethods->xLock(real_file(f), level);
}
int fault_unlock(sqlite3_file* f, int level) { return real_file(f)->pMethods->xUnlock(real_file(f), level); }
int fault_check_lock(sqlite3_file* f, int* out) { return real_file(f)->pMethods->xCheckReservedLock(real_file(f), out); }
int fault_control(sqlite3_file* f, int op, void* arg) { return real_file(f)->pMethods->xFileControl(real_file(f), op, arg); }
int fault_sector(sqlite3_file* f) { return real_file(f)->pMethods->xSectorSize(real_file(f)); }
int fault_device(sqlite3_file* f) { return real_file(f)->pMethods->xDeviceCharacteristics(real_file(f)); }
int fault_shm_map(sqlite3_file* f, int page, int size, int extend, void volatile** p) {
  return real_file(f)->pMethods->xShmMap(real_file(f), page, size, extend, p);
}
int fault_shm_lock(sqlite3_file* f, int offset, int n, int flags) {
  // Taking a WAL lock counts as a lock; releasing one cannot fail.
  if ((flags & SQLITE_SHM_LOCK) && fault_now(f, StoreFaults::Kind::Lock)) return SQLITE_IOERR_SHMLOCK;
  return real_file(f)->pMethods->xShmLock(real_file(f), offset, n, flags);
}
void fault_shm_barrier(sqlite3_file* f) { real_file(f)->pMethods->xShmBarrier(real_file(f)); }
int fault_shm_unmap(sqlite3_file* f, int del) { return real_file(f)->pMethods->xShmUnmap(real_file(f), del); }

// Version 2 (shared memory for WAL; no memory-mapped I/O, which would bypass xWrite).
const sqlite3_io_methods kFaultIo = {2,           fault_close,  fault_read,    fault_write,      fault_truncate,
                                     fault_sync,  fault_size,   fault_lock,    fault_unlock,     fault_check_lock,
                                     fault_control, fault_sector, fault_device, fault_shm_map,   fault_shm_lock,
                                     fault_shm_barrier, fault_shm_unmap, nullptr, nullptr};

int fault_open(sqlite3_vfs* vfs, const char* name, sqlite3_file* file, int flags, int* out_flags) {
  FaultVfs* fv = reinterpret_cast<FaultVfs*>(vfs);
  FaultFile* f = reinterpret_cast<FaultFile*>(file);
  f->base.pMethods = nullptr;
  f->faults = fv->faults;
  f->real = reinterpret_cast<sqlite3_file*>(f + 1);
  const int rc = fv->real->xOpen(fv->real, name, f->real, flags, out_flags);
  if (f->real->pMethods) f->base.pMethods = &kFaultIo;
  return rc;
}

std::unique_ptr<FaultVfs> make_fault_vfs(StoreFaults* faults) {
  static long next_id = 0;
  auto fv = std::make_unique<FaultVfs>();
  fv->real = sqlite3_vfs_find(nullptr);
  fv->faults = faults;
  fv->name = "lucent-faults-" + std::to_string(++next_id);
  fv->vfs = *fv->real;  // every method but xOpen is the default VFS's own
  fv->vfs.szOsFile = int(sizeof(FaultFile)) + fv->real->szOsFile;
  fv->vfs.zName = fv->name.c_str();
  fv->vfs.pNext = nullptr;
  fv->vfs.xOpen = fault_open;
  if (sqlite3_vfs_register(&fv->vfs, 0) != SQLITE_OK) return nullptr;
  return fv;
}

}  // namespace

const char* schema_migration(int v) { return v >= 0 && v < kSchemaVersion ? kMigrations[v] : ""; }

struct Store::Impl {
  sqlite3* db = nullptr;
  std::string path;
  long records = 0;
  std::unique_ptr<FaultVfs> fault_vfs;

  ~Impl() {
    if (db) sqlite3_close_v2(db);
    if (fault_vfs) sqlite3_vfs_unregister(&fault_vfs->vfs);
  }

  // What the failure means for the session, after SQLite's own words.
  std::string consequence() const {
    switch (sqlite3_extended_errcode(db) & 0xff) {
      case SQLITE_FULL: return " (the disk or the database is full; no response was lost)";
      case SQLITE_READONLY: return " (the database cannot be written)";
      case SQLITE_IOERR:
        return " (the disk failed to read, write, sync or lock the database; every response committed before it is "
               "kept: run the session again to resume)";
      default: return "";
    }
  }

  Error fail(const std::string& what) const {
    return Error::runtime(path + ": " + what + ": " + sqlite3_errmsg(db) + consequence());
  }

  Status exec(const std::string& sql, const char* what) {
    char* err = nullptr;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string m = path + ": " + what + ": " + (err ? err : "error") + consequence();
      sqlite3_free(err);
      return Error::runtime(m);
    }
    return {};
  }
};

namespace {

// A prepared statement with positional binds.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) { ok_ = sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) == SQLITE_OK; }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool ok() const { return ok_; }
  Stmt& bind(int i, int64_t v) {
    sqlite3_bind_int64(s_, i, v);
    return *this;
  }
  Stmt& bind(int i, int v) { return bind(i, int64_t(v)); }
  Stmt& bind(int i, double v) {
    sqlite3_bind_double(s_, i, v);
    return *this;
  }
  Stmt& bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), int(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind_null(int i) {
    sqlite3_bind_null(s_, i);
    return *this;
  }
  int step() { return sqlite3_step(s_); }
  // Ready for the next row's binds.
  void reset() {
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  int64_t i64(int c) const { return sqlite3_column_int64(s_, c); }
  double num(int c) const { return sqlite3_column_double(s_, c); }
  bool is_null(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
  std::string text(int c) const {
    const unsigned char* t = sqlite3_column_text(s_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }

 private:
  sqlite3_stmt* s_ = nullptr;
  bool ok_ = false;
};

}  // namespace

Store::Store(std::unique_ptr<Impl> impl, std::string path) : impl_(std::move(impl)), path_(std::move(path)) {}
Store::~Store() = default;

Result<std::unique_ptr<Store>> Store::open(const std::filesystem::path& path, const StoreOptions& options) {
  auto impl = std::make_unique<Impl>();
  impl->path = path.string();
  std::error_code ec;
  if (path.has_parent_path() && !std::filesystem::is_directory(path.parent_path(), ec))
    return Error::bad_input(path.string() + ": the folder " + path.parent_path().string() + " does not exist");
  if (options.faults) {
    impl->fault_vfs = make_fault_vfs(options.faults);
    if (!impl->fault_vfs) return Error::runtime(path.string() + ": cannot register the fault-injecting VFS");
  }
  if (sqlite3_open_v2(path.c_str(), &impl->db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      impl->fault_vfs ? impl->fault_vfs->name.c_str() : nullptr) != SQLITE_OK)
    return Error::runtime(path.string() + ": cannot open the database: " +
                          (impl->db ? sqlite3_errmsg(impl->db) : std::string("out of memory")));
  sqlite3_busy_timeout(impl->db, 5000);
  if (sqlite3_db_readonly(impl->db, "main") == 1)
    return Error::runtime(path.string() + ": the database is read-only; sessions need to write their responses");
  // Refuse an almost full disk now rather than at trial 57.
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  if (const std::optional<double> free = platform::free_disk_bytes(dir); free && *free < 1024.0 * 1024.0)
    return Error::runtime(path.string() + ": less than 1 MiB free on its disk; free some space before a session");

  {
    Stmt jm(impl->db, "PRAGMA journal_mode = WAL");
    if (!jm.ok() || jm.step() != SQLITE_ROW)
      return impl->fail("cannot switch to write-ahead logging (is the file or its folder read-only?)");
    if (jm.text(0) != "wal") return Error::runtime(path.string() + ": the database cannot use write-ahead logging");
  }
  if (Status s = impl->exec("PRAGMA synchronous = FULL", "set synchronous"); !s) return s.error();
  if (options.max_pages > 0) {
    if (Status s = impl->exec("PRAGMA max_page_count = " + std::to_string(options.max_pages), "limit pages"); !s)
      return s.error();
  }

  if (sqlite3_create_function_v2(impl->db, "lucent_sha256", 1, SQLITE_UTF8 | SQLITE_DETERMINISTIC, nullptr, sql_sha256,
                                 nullptr, nullptr, nullptr) != SQLITE_OK)
    return impl->fail("register lucent_sha256");
  auto schema_version = [&] {
    Stmt v(impl->db, "PRAGMA user_version");
    return v.ok() && v.step() == SQLITE_ROW ? int(v.i64(0)) : 0;
  };
  int version = schema_version();
  if (version > kSchemaVersion)
    return Error::bad_input(path.string() + ": written by a newer Lucent (schema " + std::to_string(version) +
                            ", this one knows up to " + std::to_string(kSchemaVersion) + ")");
  if (version < kSchemaVersion) {
    // Another booth may be creating or migrating the same file at this moment: the version is read
    // again under the write lock, and the migrations it still needs run in that one transaction.
    if (Status s = impl->exec("BEGIN IMMEDIATE", "lock the schema"); !s) return s.error();
    for (int v = schema_version(); v < kSchemaVersion; ++v) {
      const std::string sql = std::string(kMigrations[v]) + "PRAGMA user_version = " + std::to_string(v + 1) + ";";
      if (Status s = impl->exec(sql, "create the schema"); !s) {
        impl->exec("ROLLBACK", "rollback").ok();
        return s.error();
      }
    }
    {
      Stmt fk(impl->db, "PRAGMA foreign_key_check");
      if (fk.ok() && fk.step() == SQLITE_ROW) {
        const std::string table = fk.text(0);
        impl->exec("ROLLBACK", "rollback").ok();
        return Error::runtime(path.string() + ": the schema migration left a dangling reference in table " + table +
                              "; the database is unchanged");
      }
    }
    if (Status s = impl->exec("COMMIT", "create the schema"); !s) {
      impl->exec("ROLLBACK", "rollback").ok();
      return s.error();
    }
  }
  // Foreign keys are enforced from here on (the migrations rebuild tables with them off, as SQLite's
  // procedure asks, and check them before their commit).
  if (Status s = impl->exec("PRAGMA foreign_keys = ON", "enable foreign keys"); !s) return s.error();
  // A write now proves the database writable (permissions, a read-only medium, a full disk).
  if (Status s = impl->exec("BEGIN IMMEDIATE; CREATE TEMP TABLE IF NOT EXISTS probe(x); ROLLBACK;", "test a write"); !s)
    return s.error();
  return std::unique_ptr<Store>(new Store(std::move(impl), path.string()));
}

namespace {

// The Latin-square row a participant ID gives: its last digits, counted from 1 ("P07" -> 6).
std::optional<int> participant_number(const std::string& id) {
  size_t end = id.size();
  while (end > 0 && !std::isdigit(static_cast<unsigned char>(id[end - 1]))) --end;
  size_t begin = end;
  while (begin > 0 && std::isdigit(static_cast<unsigned char>(id[begin - 1]))) --begin;
  if (begin == end || end - begin > 9) return std::nullopt;
  return std::stoi(id.substr(begin, end - begin));
}

}  // namespace

Result<int> latin_row_for(const std::string& participant) {
  std::optional<int> n = participant_number(participant);
  if (!n || *n < 1)
    return Error::bad_input("--latin-row participant: the ID '" + participant + "' ends in no participant number (P07 gives row 6)")
        .with_setting("latin-row");
  return *n - 1;
}

Result<SessionRecord> Store::open_session(const Protocol& p, const std::string& participant, const std::string& kind,
                                          const SessionOptions& options) {
  sqlite3* db = impl_->db;
  if (participant.empty()) return Error::bad_input("the participant ID is empty");
  if (Status s = impl_->exec("BEGIN IMMEDIATE", "start a transaction"); !s) return s.error();
  auto rollback = [&](Error e) -> Result<SessionRecord> {
    impl_->exec("ROLLBACK", "rollback").ok();
    return e;
  };
  const std::string now = utc_now();
  {
    Stmt ins(db, "INSERT OR IGNORE INTO protocol (hash, name, version, text, added_at, conditions_csv) VALUES (?, ?, ?, ?, ?, ?)");
    ins.bind(1, p.hash).bind(2, p.name).bind(3, p.version).bind(4, p.text).bind(5, now).bind(6, p.conditions_csv);
    if (ins.step() != SQLITE_DONE) return rollback(impl_->fail("store the protocol"));
    Stmt part(db, "INSERT OR IGNORE INTO participant (id, created_at) VALUES (?, ?)");
    part.bind(1, participant).bind(2, now);
    if (part.step() != SQLITE_DONE) return rollback(impl_->fail("store the participant"));
  }
  int64_t protocol_id = 0;
  {
    Stmt q(db, "SELECT id FROM protocol WHERE hash = ?");
    q.bind(1, p.hash);
    if (q.step() != SQLITE_ROW) return rollback(impl_->fail("find the protocol"));
    protocol_id = q.i64(0);
  }
  {
    // The participant form, kept as first given (a rerun or a resume does not overwrite it).
    Stmt info(db, "INSERT OR IGNORE INTO participant_info (participant_id, protocol_id, field, value, recorded_at) "
                  "VALUES (?, ?, ?, ?, ?)");
    for (const auto& [field, value] : options.info) {
      info.reset();
      info.bind(1, participant).bind(2, protocol_id).bind(3, field).bind(4, value).bind(5, now);
      if (info.step() != SQLITE_DONE) return rollback(impl_->fail("store the participant's information"));
    }
  }
  SessionRecord rec;
  rec.participant = participant;
  {
    Stmt q(db,
           "SELECT id, number, kind, status, seed, latin_row, started_at FROM session "
           "WHERE participant_id = ? AND protocol_id = ? ORDER BY number DESC LIMIT 1");
    q.bind(1, participant).bind(2, protocol_id);
    if (q.step() == SQLITE_ROW) {
      rec.id = q.i64(0);
      rec.number = int(q.i64(1));
      rec.kind = q.text(2);
      rec.status = q.text(3);
      rec.schedule.seed = std::stoull(q.text(4), nullptr, 16);
      rec.schedule.latin_row = int(q.i64(5));
      if (rec.status == "finished" && !options.rerun)
        return rollback(Error::bad_input("participant '" + participant + "' finished session " +
                                         std::to_string(rec.number) + " of " + p.name + " (started " + q.text(6) +
                                         "); a rerun runs it again as a new session").with_setting("rerun"));
    }
  }
  if (rec.id != 0 && rec.status != "finished") {
    // Resume: the stored schedule, not a recomputed one, so that nothing depends on this build.
    Stmt t(db,
           "SELECT t.trial_index, t.block, t.repetition, t.geometry, t.texture, t.lighting, t.area, t.view, c.factors, "
           "t.first_level, t.second_level FROM trial t LEFT JOIN condition c ON c.id = t.condition_id "
           "WHERE t.session_id = ? ORDER BY t.trial_index");
    t.bind(1, rec.id);
    while (t.step() == SQLITE_ROW) {
      Condition c = t.is_null(8) ? Condition{t.text(3), t.text(4), t.text(5), t.text(6), t.text(7)}
                                 : Condition::from_key(t.text(8));
      rec.schedule.trials.push_back({int(t.i64(0)), int(t.i64(1)), int(t.i64(2)), std::move(c), t.text(9), t.text(10)});
    }
    Stmt a(db, "SELECT trial_index FROM response WHERE session_id = ?");
    a.bind(1, rec.id);
    while (a.step() == SQLITE_ROW) rec.answered.insert(int(a.i64(0)));
    if (rec.status == "aborted") {
      Stmt u(db, "UPDATE session SET status = 'running', ended_at = NULL WHERE id = ?");
      u.bind(1, rec.id);
      if (u.step() != SQLITE_DONE) return rollback(impl_->fail("resume the session"));
      rec.status = "running";
    }
  } else {
    // New: the next Latin-square row across this protocol's participants of the same kind (live
    // or simulated; imported sessions have none), unless the row is given.
    int row = 0;
    {
      const bool simulated = kind == "simulated";
      Stmt c(db, simulated ? "SELECT COUNT(*) FROM session WHERE protocol_id = ? AND number = 1 AND kind = 'simulated'"
                           : "SELECT COUNT(*) FROM session WHERE protocol_id = ? AND number = 1 AND kind IN ('gui', 'headless')");
      c.bind(1, protocol_id);
      if (c.step() == SQLITE_ROW) row = int(c.i64(0));
    }
    const int number = rec.id == 0 ? 1 : rec.number + 1;
    if (number > 1) row = rec.schedule.latin_row;  // a rerun keeps the participant's row
    if (options.latin_row) row = *options.latin_row;
    if (row < 0) return rollback(Error::bad_input("--latin-row: " + std::to_string(row) + " is below 0").with_setting("latin-row"));
    const uint64_t s = options.seed.value_or(default_seed(p, participant) + uint64_t(number - 1));
    rec.schedule = make_schedule(p, row, s);
    rec.number = number;
    rec.kind = kind;
    rec.status = "running";
    char seed_hex[17];
    std::snprintf(seed_hex, sizeof seed_hex, "%016llx", static_cast<unsigned long long>(s));
    Stmt ins(db,
             "INSERT INTO session (participant_id, protocol_id, number, kind, status, app_version, seed, latin_row, "
             "started_at) VALUES (?, ?, ?, ?, 'running', ?, ?, ?, ?)");
    ins.bind(1, participant).bind(2, protocol_id).bind(3, number).bind(4, kind).bind(5, std::string(kVersion));
    ins.bind(6, std::string(seed_hex)).bind(7, row).bind(8, now);
    if (ins.step() != SQLITE_DONE) return rollback(impl_->fail("create the session"));
    rec.id = sqlite3_last_insert_rowid(db);
    Stmt cond(db, "INSERT OR IGNORE INTO condition (geometry, texture, lighting, area, view, factors) VALUES (?, ?, ?, ?, ?, ?)");
    Stmt one(db,
             "INSERT INTO trial (session_id, trial_index, block, repetition, geometry, texture, lighting, area, view, "
             "first_level, second_level, condition_id) SELECT ?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, id "
             "FROM condition WHERE factors = ?12");
    for (const Trial& t : rec.schedule.trials) {
      const std::string key = t.condition.key();
      cond.reset();
      cond.bind(1, t.condition.geometry).bind(2, t.condition.texture).bind(3, t.condition.lighting);
      cond.bind(4, t.condition.area).bind(5, t.condition.view).bind(6, key);
      if (cond.step() != SQLITE_DONE) return rollback(impl_->fail("store the conditions"));
      one.reset();
      one.bind(1, rec.id).bind(2, t.index).bind(3, t.block).bind(4, t.repetition).bind(5, t.condition.geometry);
      one.bind(6, t.condition.texture).bind(7, t.condition.lighting).bind(8, t.condition.area).bind(9, t.condition.view);
      if (t.first.empty()) one.bind_null(10).bind_null(11);
      else one.bind(10, t.first).bind(11, t.second);
      one.bind(12, key);
      if (one.step() != SQLITE_DONE) return rollback(impl_->fail("store the schedule"));
    }
  }
  if (Status s = impl_->exec("COMMIT", "commit the session"); !s) return rollback(s.error());
  return rec;
}

Status Store::record(const Response& r) {
  sqlite3* db = impl_->db;
  ++impl_->records;
  if (Status s = impl_->exec("BEGIN IMMEDIATE", "start a transaction"); !s) return s;
  std::string hash;
  {
    Stmt q(db, "SELECT p.hash FROM session s JOIN protocol p ON p.id = s.protocol_id WHERE s.id = ?");
    q.bind(1, r.session_id);
    if (q.step() != SQLITE_ROW) {
      impl_->exec("ROLLBACK", "rollback").ok();
      return Error::runtime(impl_->path + ": session " + std::to_string(r.session_id) + " does not exist");
    }
    hash = q.text(0);
  }
  Stmt ins(db,
           "INSERT INTO response (session_id, trial_index, rating, value, choice, rt_ms, shown_at, answered_at, "
           "protocol_hash, app_version, condition_id) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, "
           "(SELECT condition_id FROM trial WHERE session_id = ?1 AND trial_index = ?2))");
  ins.bind(1, r.session_id).bind(2, r.trial_index);
  if (r.rating) ins.bind(3, *r.rating);
  else ins.bind_null(3);
  if (r.value) ins.bind(4, *r.value);
  else if (r.rating) ins.bind(4, double(*r.rating));
  else ins.bind_null(4);
  if (r.choice.empty()) ins.bind_null(5);
  else ins.bind(5, r.choice);
  if (r.rt_ms >= 0) ins.bind(6, r.rt_ms);
  else ins.bind_null(6);
  if (r.shown_at.empty()) ins.bind_null(7);
  else ins.bind(7, r.shown_at);
  ins.bind(8, r.answered_at.empty() ? utc_now() : r.answered_at).bind(9, hash).bind(10, std::string(kVersion));
  if (ins.step() != SQLITE_DONE) {
    const bool dup = (sqlite3_extended_errcode(db) == SQLITE_CONSTRAINT_UNIQUE);
    Error e = dup ? Error::runtime(impl_->path + ": trial " + std::to_string(r.trial_index) + " of session " +
                                   std::to_string(r.session_id) + " already has a response; it is never overwritten")
                  : impl_->fail("store the response to trial " + std::to_string(r.trial_index));
    impl_->exec("ROLLBACK", "rollback").ok();
    return e;
  }
  const int64_t response_id = sqlite3_last_insert_rowid(db);
  // A matching's final parameters and its trajectory, in the same transaction.
  if (!r.parameters.empty()) {
    Stmt par(db, "INSERT INTO response_parameter (response_id, name, value) VALUES (?, ?, ?)");
    for (const auto& [name, value] : r.parameters) {
      par.reset();
      par.bind(1, response_id).bind(2, name).bind(3, value);
      if (par.step() != SQLITE_DONE) {
        Error e = impl_->fail("store the matched parameters of trial " + std::to_string(r.trial_index));
        impl_->exec("ROLLBACK", "rollback").ok();
        return e;
      }
    }
    Stmt adj(db, "INSERT INTO adjustment (session_id, trial_index, step, t_ms, parameters) VALUES (?, ?, ?, ?, ?)");
    for (size_t i = 0; i < r.trajectory.size(); ++i) {
      std::string text;
      for (size_t k = 0; k < r.parameters.size() && k < r.trajectory[i].values.size(); ++k) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.17g", r.trajectory[i].values[k]);
        text += (text.empty() ? "" : ";") + r.parameters[k].first + "=" + buf;
      }
      adj.reset();
      adj.bind(1, r.session_id).bind(2, r.trial_index).bind(3, int64_t(i)).bind(4, r.trajectory[i].t_ms).bind(5, text);
      if (adj.step() != SQLITE_DONE) {
        Error e = impl_->fail("store the adjustment of trial " + std::to_string(r.trial_index));
        impl_->exec("ROLLBACK", "rollback").ok();
        return e;
      }
    }
  }
  if (kKillAt > 0 && impl_->records == kKillAt) platform::kill_self();  // fault injection: uncommitted
  if (Status s = impl_->exec("COMMIT", "commit the response"); !s) {
    impl_->exec("ROLLBACK", "rollback").ok();
    return s;
  }
  if (kKillAfter > 0 && impl_->records == kKillAfter) platform::kill_self();  // fault injection: committed
  return {};
}

Status Store::set_status(int64_t session_id, const std::string& status) {
  Stmt u(impl_->db, "UPDATE session SET status = ?, ended_at = ? WHERE id = ?");
  u.bind(1, status);
  if (status == "running") u.bind_null(2);
  else u.bind(2, utc_now());
  u.bind(3, session_id);
  if (u.step() != SQLITE_DONE) return impl_->fail("set the session's status");
  return {};
}

Status Store::record_info(const Protocol& p, const std::string& participant,
                          const std::map<std::string, std::string>& info) {
  if (Status s = impl_->exec("BEGIN IMMEDIATE", "start a transaction"); !s) return s;
  Stmt q(impl_->db,
         "INSERT OR IGNORE INTO participant_info (participant_id, protocol_id, field, value, recorded_at) "
         "SELECT ?, id, ?, ?, ? FROM protocol WHERE hash = ?");
  const std::string now = utc_now();
  for (const auto& [field, value] : info) {
    q.reset();
    q.bind(1, participant).bind(2, field).bind(3, value).bind(4, now).bind(5, p.hash);
    if (q.step() != SQLITE_DONE) {
      Error e = impl_->fail("store the participant's information");
      impl_->exec("ROLLBACK", "rollback").ok();
      return e;
    }
  }
  if (Status s = impl_->exec("COMMIT", "commit the participant's information"); !s) {
    impl_->exec("ROLLBACK", "rollback").ok();
    return s;
  }
  return {};
}

Result<std::map<std::string, std::string>> Store::info(const Protocol& p, const std::string& participant) const {
  Stmt q(impl_->db,
         "SELECT i.field, i.value FROM participant_info i JOIN protocol p ON p.id = i.protocol_id "
         "WHERE i.participant_id = ? AND p.hash = ?");
  if (!q.ok()) return impl_->fail("read the participant's information");
  q.bind(1, participant).bind(2, p.hash);
  std::map<std::string, std::string> out;
  while (q.step() == SQLITE_ROW) out[q.text(0)] = q.text(1);
  return out;
}

Status Store::import_rows(const Protocol& p, const std::vector<ImportRow>& rows, const std::string& source) {
  // One imported session per participant, holding the file's rows as its schedule, all in one
  // transaction: the whole file or nothing.
  std::map<std::string, std::vector<const ImportRow*>> by_participant;
  for (const ImportRow& r : rows) by_participant[r.participant].push_back(&r);
  for (const auto& [participant, list] : by_participant) {
    Stmt q(impl_->db,
           "SELECT COUNT(*) FROM session s JOIN protocol p ON p.id = s.protocol_id "
           "WHERE s.participant_id = ? AND p.hash = ?");
    q.bind(1, participant).bind(2, p.hash);
    if (q.step() == SQLITE_ROW && q.i64(0) > 0)
      return Error::bad_input(source + ": line " + std::to_string(list.front()->line) + ": participant '" + participant +
                              "' already has data for this protocol in " + impl_->path +
                              "; nothing is overwritten (nothing was imported)");
  }
  if (Status s = impl_->exec("BEGIN IMMEDIATE", "start the import"); !s) return s;
  auto rollback = [&](Error e) -> Status {
    impl_->exec("ROLLBACK", "rollback").ok();
    return e;
  };
  const std::string now = utc_now();
  {
    Stmt ins(impl_->db, "INSERT OR IGNORE INTO protocol (hash, name, version, text, added_at, conditions_csv) VALUES (?, ?, ?, ?, ?, ?)");
    ins.bind(1, p.hash).bind(2, p.name).bind(3, p.version).bind(4, p.text).bind(5, now).bind(6, p.conditions_csv);
    if (ins.step() != SQLITE_DONE) return rollback(impl_->fail("store the protocol"));
  }
  for (const auto& [participant, list] : by_participant) {
    Stmt part(impl_->db, "INSERT OR IGNORE INTO participant (id, created_at) VALUES (?, ?)");
    part.bind(1, participant).bind(2, now);
    if (part.step() != SQLITE_DONE) return rollback(impl_->fail("store the participant"));
    Stmt ses(impl_->db,
             "INSERT INTO session (participant_id, protocol_id, number, kind, status, app_version, seed, latin_row, "
             "started_at, ended_at) SELECT ?, id, 1, 'imported', 'finished', ?, '0', -1, ?, ? FROM protocol WHERE hash = ?");
    ses.bind(1, participant).bind(2, std::string(kVersion)).bind(3, now).bind(4, now).bind(5, p.hash);
    if (ses.step() != SQLITE_DONE) return rollback(impl_->fail("create the imported session"));
    const int64_t sid = sqlite3_last_insert_rowid(impl_->db);
    std::map<std::string, int> reps;  // repetition number per condition
    Stmt cond(impl_->db, "INSERT OR IGNORE INTO condition (geometry, texture, lighting, area, view, factors) VALUES (?, ?, ?, ?, ?, ?)");
    Stmt tr(impl_->db,
            "INSERT INTO trial (session_id, trial_index, block, repetition, geometry, texture, lighting, area, view, "
            "condition_id) SELECT ?1, ?2, 0, ?3, ?4, ?5, ?6, ?7, ?8, id FROM condition WHERE factors = ?9");
    Stmt rs(impl_->db,
            "INSERT INTO response (session_id, trial_index, rating, value, rt_ms, shown_at, answered_at, protocol_hash, "
            "app_version, condition_id) VALUES (?1, ?2, ?3, ?4, ?5, NULL, ?6, ?7, ?8, "
            "(SELECT condition_id FROM trial WHERE session_id = ?1 AND trial_index = ?2))");
    for (size_t i = 0; i < list.size(); ++i) {
      const ImportRow& r = *list[i];
      const int index = r.trial ? *r.trial : int(i);
      const std::string key = r.condition.key();
      const int rep = reps[key]++;
      cond.reset();
      cond.bind(1, r.condition.geometry).bind(2, r.condition.texture).bind(3, r.condition.lighting);
      cond.bind(4, r.condition.area).bind(5, r.condition.view).bind(6, key);
      if (cond.step() != SQLITE_DONE) return rollback(impl_->fail("store the conditions"));
      tr.reset();
      rs.reset();
      tr.bind(1, sid).bind(2, index).bind(3, rep).bind(4, r.condition.geometry).bind(5, r.condition.texture);
      tr.bind(6, r.condition.lighting).bind(7, r.condition.area).bind(8, r.condition.view).bind(9, key);
      if (tr.step() != SQLITE_DONE)
        return rollback(Error::bad_input(source + ": line " + std::to_string(r.line) + ": trial " +
                                         std::to_string(index) + " of participant '" + participant +
                                         "' appears twice (nothing was imported)"));
      rs.bind(1, sid).bind(2, index);
      if (r.value) rs.bind_null(3).bind(4, *r.value);
      else rs.bind(3, r.rating).bind(4, double(r.rating));
      if (r.rt_ms >= 0) rs.bind(5, r.rt_ms);
      else rs.bind_null(5);
      rs.bind(6, r.timestamp.empty() ? now : r.timestamp).bind(7, p.hash).bind(8, std::string(kVersion));
      if (rs.step() != SQLITE_DONE) return rollback(impl_->fail("import line " + std::to_string(r.line)));
    }
  }
  if (Status s = impl_->exec("COMMIT", "commit the import"); !s) return rollback(s.error());
  return {};
}

Result<std::vector<RatingRow>> Store::ratings(const std::string& protocol_hash) const {
  Stmt q(impl_->db,
         "SELECT s.participant_id, s.status, c.factors, t.repetition, r.rating, r.value, r.choice, t.first_level, "
         "t.second_level FROM response r JOIN trial t ON t.session_id = r.session_id AND t.trial_index = r.trial_index "
         "JOIN condition c ON c.id = t.condition_id "
         "JOIN session s ON s.id = r.session_id JOIN protocol p ON p.id = s.protocol_id "
         "WHERE ?1 = '' OR p.hash = ?1 ORDER BY r.id");
  if (!q.ok()) return impl_->fail("read the ratings");
  q.bind(1, protocol_hash);
  std::vector<RatingRow> out;
  while (q.step() == SQLITE_ROW) {
    RatingRow row;
    row.participant = q.text(0);
    row.session_status = q.text(1);
    row.condition = Condition::from_key(q.text(2));
    row.repetition = int(q.i64(3));
    row.value = q.num(5);
    row.rating = q.is_null(4) ? int(std::lround(row.value)) : int(q.i64(4));
    row.choice = q.text(6);
    row.first = q.text(7);
    row.second = q.text(8);
    out.push_back(std::move(row));
  }
  return out;
}

Result<int64_t> Store::count_responses(int64_t session_id) const {
  Stmt q(impl_->db, session_id ? "SELECT COUNT(*) FROM response WHERE session_id = ?" : "SELECT COUNT(*) FROM response");
  if (session_id) q.bind(1, session_id);
  if (q.step() != SQLITE_ROW) return impl_->fail("count responses");
  return q.i64(0);
}

struct StoreReader::Impl {
  sqlite3* db = nullptr;
  std::string path;
  ~Impl() {
    if (db) sqlite3_close_v2(db);
  }
  Error fail(const std::string& what) const {
    return Error::runtime(path + ": " + what + ": " + sqlite3_errmsg(db) + " (is this a Lucent session database?)");
  }
};

StoreReader::StoreReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StoreReader::~StoreReader() = default;

Result<std::unique_ptr<StoreReader>> StoreReader::open(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Error::bad_input(path.string() + ": no such database");
  auto impl = std::make_unique<Impl>();
  impl->path = path.string();
  if (sqlite3_open_v2(path.c_str(), &impl->db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
    return Error::bad_input(path.string() + ": cannot open the database");
  return std::unique_ptr<StoreReader>(new StoreReader(std::move(impl)));
}

Result<std::vector<StoreReader::StoredProtocol>> StoreReader::protocols() const {
  Stmt q(impl_->db, "SELECT text, name, conditions_csv FROM protocol");
  if (!q.ok()) return impl_->fail("read the protocols");
  std::vector<StoredProtocol> out;
  while (q.step() == SQLITE_ROW) out.push_back({q.text(0), q.text(1), q.text(2)});
  return out;
}

Result<std::vector<StoreReader::SessionSummary>> StoreReader::sessions(const std::string& protocol_hash) const {
  Stmt q(impl_->db,
         "SELECT s.id, s.participant_id, s.status, s.number, (SELECT COUNT(*) FROM response r WHERE r.session_id = s.id), "
         "(SELECT COUNT(*) FROM trial t WHERE t.session_id = s.id), s.kind, s.latin_row FROM session s JOIN protocol p ON p.id = s.protocol_id "
         "WHERE p.hash = ?1 ORDER BY s.participant_id, s.number");
  if (!q.ok()) return impl_->fail("list the sessions");
  q.bind(1, protocol_hash);
  std::vector<SessionSummary> out;
  while (q.step() == SQLITE_ROW) {
    SessionSummary s;
    s.id = q.i64(0);
    s.participant = q.text(1);
    s.status = q.text(2);
    s.number = q.i64(3);
    s.answered = q.i64(4);
    s.trials = q.i64(5);
    s.kind = q.text(6);
    s.latin_row = q.i64(7);
    out.push_back(std::move(s));
  }
  return out;
}

Result<std::vector<StoreReader::StoredCondition>> StoreReader::conditions() const {
  Stmt q(impl_->db, "SELECT id, factors FROM condition");
  if (!q.ok()) return impl_->fail("read the conditions");
  std::vector<StoredCondition> out;
  while (q.step() == SQLITE_ROW) out.push_back({q.i64(0), Condition::from_key(q.text(1))});
  return out;
}

Result<std::vector<StoreReader::CellSum>> StoreReader::cell_sums(const std::string& protocol_hash, bool finished_only) const {
  Stmt q(impl_->db,
         "SELECT session_id, condition_id, SUM(value), COUNT(value) FROM response WHERE session_id IN "
         "(SELECT s.id FROM session s JOIN protocol p ON p.id = s.protocol_id WHERE p.hash = ?1 AND "
         "(?2 = 0 OR s.status = 'finished')) GROUP BY session_id, condition_id");
  if (!q.ok()) return impl_->fail("sum the ratings");
  q.bind(1, protocol_hash).bind(2, finished_only ? 1 : 0);
  std::vector<CellSum> out;
  while (q.step() == SQLITE_ROW) {
    CellSum c;
    c.session_id = q.i64(0);
    c.condition_id = q.i64(1);
    c.sum = q.num(2);
    c.count = q.i64(3);
    out.push_back(c);
  }
  return out;
}

Result<std::vector<StoreReader::Answer>> StoreReader::answers(const std::string& protocol_hash) const {
  Stmt q(impl_->db,
         "SELECT r.session_id, r.id, r.trial_index, c.factors, r.value, r.choice, t.first_level, t.second_level "
         "FROM response r JOIN trial t ON t.session_id = r.session_id AND t.trial_index = r.trial_index "
         "JOIN condition c ON c.id = t.condition_id JOIN session s ON s.id = r.session_id "
         "JOIN protocol p ON p.id = s.protocol_id WHERE p.hash = ? ORDER BY r.id");
  if (!q.ok()) return impl_->fail("read the responses");
  q.bind(1, protocol_hash);
  std::vector<Answer> out;
  while (q.step() == SQLITE_ROW) {
    Answer a;
    a.session_id = q.i64(0);
    a.response_id = q.i64(1);
    a.trial_index = int(q.i64(2));
    a.condition = Condition::from_key(q.text(3));
    if (!q.is_null(4)) a.value = q.num(4);
    a.choice = q.text(5);
    a.first = q.text(6);
    a.second = q.text(7);
    out.push_back(std::move(a));
  }
  return out;
}

Result<std::map<int64_t, std::map<std::string, double>>> StoreReader::parameters(const std::string& protocol_hash) const {
  Stmt q(impl_->db,
         "SELECT rp.response_id, rp.name, rp.value FROM response_parameter rp JOIN response r ON r.id = rp.response_id "
         "JOIN session s ON s.id = r.session_id JOIN protocol p ON p.id = s.protocol_id WHERE p.hash = ?");
  if (!q.ok()) return impl_->fail("read the matched parameters");
  q.bind(1, protocol_hash);
  std::map<int64_t, std::map<std::string, double>> out;
  while (q.step() == SQLITE_ROW) out[q.i64(0)][q.text(1)] = q.num(2);
  return out;
}

Result<std::vector<std::pair<double, std::string>>> StoreReader::adjustment(int64_t session_id, int trial_index) const {
  Stmt q(impl_->db, "SELECT t_ms, parameters FROM adjustment WHERE session_id = ? AND trial_index = ? ORDER BY step");
  if (!q.ok()) return impl_->fail("read the adjustment");
  q.bind(1, session_id).bind(2, trial_index);
  std::vector<std::pair<double, std::string>> out;
  while (q.step() == SQLITE_ROW) out.push_back({q.num(0), q.text(1)});
  return out;
}

Result<std::map<std::string, std::map<std::string, std::string>>> StoreReader::participant_info(
    const std::string& protocol_hash) const {
  Stmt q(impl_->db,
         "SELECT i.participant_id, i.field, i.value FROM participant_info i JOIN protocol p ON p.id = i.protocol_id "
         "WHERE p.hash = ?");
  if (!q.ok()) return impl_->fail("read the participants' information");
  q.bind(1, protocol_hash);
  std::map<std::string, std::map<std::string, std::string>> out;
  while (q.step() == SQLITE_ROW) out[q.text(0)][q.text(1)] = q.text(2);
  return out;
}

std::vector<std::string> StoreReader::response_columns(const Protocol& p) {
  std::vector<std::string> cols = {"participant_id", "session", "session_kind", "session_status", "latin_row", "trial",
                                   "block", "repetition"};
  for (const Factor& f : p.factors) cols.push_back(f.name);
  cols.insert(cols.end(), {"first", "second", "rating", "value", "choice"});
  for (const MatchParameter& m : p.matching.parameters) cols.push_back("matched_" + m.name);
  cols.insert(cols.end(), {"rt_ms", "shown_at", "answered_at"});
  return cols;
}

Result<std::vector<std::vector<std::string>>> StoreReader::response_rows(const Protocol& p) const {
  Stmt q(impl_->db,
         "SELECT s.participant_id, s.number, s.kind, s.status, s.latin_row, t.trial_index, t.block, t.repetition, "
         "c.factors, t.first_level, t.second_level, r.rating, r.value, r.choice, r.id, r.rt_ms, r.shown_at, r.answered_at "
         "FROM response r JOIN trial t ON t.session_id = r.session_id AND t.trial_index = r.trial_index "
         "JOIN condition c ON c.id = t.condition_id "
         "JOIN session s ON s.id = r.session_id JOIN protocol pr ON pr.id = s.protocol_id WHERE pr.hash = ? "
         "ORDER BY s.participant_id, s.number, t.trial_index");
  if (!q.ok()) return impl_->fail("read the responses");
  q.bind(1, p.hash);
  Result<std::map<int64_t, std::map<std::string, double>>> params = parameters(p.hash);
  if (!params) return params.error();
  std::vector<std::vector<std::string>> out;
  auto text = [&](int c) { return q.is_null(c) ? std::string("NA") : q.text(c); };
  while (q.step() == SQLITE_ROW) {
    std::vector<std::string> row;
    for (int c = 0; c < 8; ++c) row.push_back(text(c));
    const Condition cond = Condition::from_key(q.text(8));
    for (const Factor& f : p.factors) {
      const std::string l = cond.level(f.name);
      row.push_back(l.empty() ? "NA" : l);
    }
    for (int c = 9; c < 14; ++c) row.push_back(text(c));
    const auto found = params->find(q.i64(14));
    for (const MatchParameter& m : p.matching.parameters) {
      if (found == params->end() || !found->second.count(m.name)) {
        row.push_back("NA");
        continue;
      }
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", found->second.at(m.name));
      row.push_back(buf);
    }
    for (int c = 15; c < 18; ++c) row.push_back(text(c));
    out.push_back(std::move(row));
  }
  return out;
}

}  // namespace lucent::experiment
