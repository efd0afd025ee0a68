#include "analysis/tables.h"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace lucent::analysis {

namespace {

struct Db {
  sqlite3* h = nullptr;
  ~Db() {
    if (h) sqlite3_close_v2(h);
  }
};

class Query {
 public:
  Query(sqlite3* db, const std::string& sql) { ok_ = sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr) == SQLITE_OK; }
  ~Query() { sqlite3_finalize(s_); }
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;
  bool ok() const { return ok_; }
  void bind(int i, const std::string& v) { sqlite3_bind_text(s_, i, v.c_str(), int(v.size()), SQLITE_TRANSIENT); }
  void bind(int i, int v) { sqlite3_bind_int(s_, i, v); }
  bool row() { return sqlite3_step(s_) == SQLITE_ROW; }
  std::string text(int c) const {
    const unsigned char* t = sqlite3_column_text(s_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  double num(int c) const { return sqlite3_column_double(s_, c); }
  int64_t i64(int c) const { return sqlite3_column_int64(s_, c); }

 private:
  sqlite3_stmt* s_ = nullptr;
  bool ok_ = false;
};

// Participants' means per cell: the first step of every table (repeated ratings averaged).
const char* kParticipantCells = R"(
  WITH pc AS (
    SELECT s.participant_id AS participant, t.geometry AS g, t.texture AS x, t.lighting AS l, t.area AS a,
           t.view AS v, AVG(r.rating) AS m
    FROM response r
    JOIN trial t ON t.session_id = r.session_id AND t.trial_index = r.trial_index
    JOIN session s ON s.id = r.session_id
    JOIN protocol p ON p.id = s.protocol_id
    WHERE p.hash = ?1 AND (?2 = 0 OR s.status = 'finished')
    GROUP BY s.participant_id, t.geometry, t.texture, t.lighting, t.area, t.view),
  cell AS (SELECT g, x, l, a, v, AVG(m) AS cm, COUNT(*) AS n FROM pc GROUP BY g, x, l, a, v)
)";

size_t index_of(const std::vector<std::string>& v, const std::string& s) {
  return size_t(std::find(v.begin(), v.end(), s) - v.begin());
}

Table empty_table(std::string id, std::string title, std::vector<std::string> rows, std::vector<std::string> cols) {
  Table t;
  t.id = std::move(id);
  t.title = std::move(title);
  t.rows = std::move(rows);
  t.columns = std::move(cols);
  t.cells.assign(t.rows.size(), std::vector<Cell>(t.columns.size()));
  return t;
}

// Marks the largest value of each row (ties all marked), where the row has more than one value.
void mark_row_max(Table& t) {
  for (auto& row : t.cells) {
    double best = -1e300;
    int n = 0;
    for (const Cell& c : row)
      if (c.value) {
        best = std::max(best, *c.value);
        ++n;
      }
    if (n < 2) continue;
    for (Cell& c : row) c.marked = c.value && *c.value == best;
  }
}

}  // namespace

Result<Analysis> analyze(const std::filesystem::path& path, const AnalysisOptions& options) {
  Db db;
  if (!std::filesystem::exists(path)) return Error::bad_input(path.string() + ": no such database");
  if (sqlite3_open_v2(path.c_str(), &db.h, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
    return Error::bad_input(path.string() + ": cannot open the database");
  auto fail = [&](const std::string& what) {
    return Error::runtime(path.string() + ": " + what + ": " + sqlite3_errmsg(db.h));
  };

  Analysis an;
  an.complete_only = options.complete_only;
  if (options.protocol) {
    Result<experiment::Protocol> p = experiment::load_protocol(*options.protocol);
    if (!p) return p.error();
    an.protocol = std::move(p).value();
  } else {
    Query q(db.h, "SELECT text, name FROM protocol");
    if (!q.ok()) return fail("read the protocols (is this a Lucent session database?)");
    std::vector<std::pair<std::string, std::string>> found;
    while (q.row()) found.push_back({q.text(0), q.text(1)});
    if (found.empty()) return Error::bad_input(path.string() + ": holds no sessions yet");
    if (found.size() > 1) {
      std::string names;
      for (const auto& f : found) names += (names.empty() ? "" : ", ") + f.second;
      return Error::bad_input(path.string() + ": holds several protocols (" + names + "); choose one with --protocol");
    }
    Result<experiment::Protocol> p = experiment::parse_protocol(found[0].first, path.string() + " (stored protocol)");
    if (!p) return p.error();
    an.protocol = std::move(p).value();
  }
  const experiment::Protocol& P = an.protocol;
  const int only_finished = options.complete_only ? 1 : 0;

  // Table 1: geometry x texture by lighting x area, fixed view.
  std::vector<std::string> rows1, cols1;
  for (const auto& g : P.geometries)
    for (const auto& x : P.textures) rows1.push_back(g + " / " + x);
  for (const auto& l : P.lightings)
    for (const auto& a : P.areas) cols1.push_back(l + " / " + a);
  an.table1 = empty_table("table1", "Table 1. Mean rating per sample, lighting and area (fixed view)", rows1, cols1);
  an.table1.note = "A texture's cell is marked when it is higher than the same geometry's no-texture cell.";
  {
    // The distributions, per participant: the same CTE, without the last aggregation.
    Query q(db.h, std::string(kParticipantCells) + "SELECT participant, g, x, l, a, v, m FROM pc ORDER BY participant");
    if (!q.ok()) return fail("read the ratings");
    q.bind(1, P.hash);
    q.bind(2, only_finished);
    std::set<std::string> people;
    while (q.row()) {
      people.insert(q.text(0));
      an.distributions[q.text(1) + "/" + q.text(2)][q.text(3) + "/" + q.text(4) + "/" + q.text(5)].push_back(q.num(6));
    }
    an.participants = people.size();
  }
  for (const auto& g : P.geometries)
    for (const auto& x : P.textures)
      for (const auto& l : P.lightings)
        for (const auto& a : P.areas) {
          auto s = an.distributions.find(g + "/" + x);
          if (s == an.distributions.end()) continue;
          auto c = s->second.find(l + "/" + a + "/fixed");
          if (c == s->second.end()) continue;
          Cell& cell = an.table1.cells[index_of(P.geometries, g) * P.textures.size() + index_of(P.textures, x)]
                                      [index_of(P.lightings, l) * P.areas.size() + index_of(P.areas, a)];
          cell.stats = describe(c->second);
        }
  {
    Query q(db.h, std::string(kParticipantCells) + "SELECT g, x, l, a, cm, n FROM cell WHERE v = 'fixed'");
    if (!q.ok()) return fail("compute Table 1");
    q.bind(1, P.hash);
    q.bind(2, only_finished);
    while (q.row()) {
      const size_t gi = index_of(P.geometries, q.text(0)), xi = index_of(P.textures, q.text(1));
      const size_t li = index_of(P.lightings, q.text(2)), ai = index_of(P.areas, q.text(3));
      if (gi >= P.geometries.size() || xi >= P.textures.size() || li >= P.lightings.size() || ai >= P.areas.size())
        continue;
      an.table1.cells[gi * P.textures.size() + xi][li * P.areas.size() + ai].value = q.num(4);
    }
  }
  // Marks: a texture above the same geometry's first texture level ("none") in that column.
  bool one_decimal = true;
  for (size_t gi = 0; gi < P.geometries.size(); ++gi)
    for (size_t col = 0; col < cols1.size(); ++col) {
      const Cell& base = an.table1.cells[gi * P.textures.size()][col];
      for (size_t xi = 1; xi < P.textures.size(); ++xi) {
        Cell& c = an.table1.cells[gi * P.textures.size() + xi][col];
        c.marked = c.value && base.value && *c.value > *base.value;
      }
    }
  for (const auto& row : an.table1.cells)
    for (const Cell& c : row)
      if (c.value && std::abs(*c.value * 10 - std::round(*c.value * 10)) > 1e-9) one_decimal = false;
  an.table1.decimals = one_decimal ? 1 : 2;  // "one decimal where the data allow", as in the paper

  auto simple = [&](Table& t, const std::string& sql, const std::vector<std::string>& cols) -> Status {
    Query q(db.h, std::string(kParticipantCells) + sql);
    if (!q.ok()) return fail("compute " + t.id);
    q.bind(1, P.hash);
    q.bind(2, only_finished);
    while (q.row()) {
      const size_t gi = index_of(P.geometries, q.text(0)), ci = index_of(cols, q.text(1));
      if (gi < t.rows.size() && ci < t.columns.size()) t.cells[gi][ci].value = q.num(2);
    }
    mark_row_max(t);
    return {};
  };
  an.table2 = empty_table("table2", "Table 2. Mean rating per area (fixed view; over lightings and textures)",
                          P.geometries, P.areas);
  if (Status s = simple(an.table2, "SELECT g, a, AVG(cm) FROM cell WHERE v = 'fixed' GROUP BY g, a", P.areas); !s)
    return s.error();
  an.table3 = empty_table("table3", "Table 3. Mean rating per lighting (fixed view; over areas and textures)",
                          P.geometries, P.lightings);
  if (Status s = simple(an.table3, "SELECT g, l, AVG(cm) FROM cell WHERE v = 'fixed' GROUP BY g, l", P.lightings); !s)
    return s.error();
  an.table4 = empty_table("table4", "Table 4. Mean rating per view (diffused lighting; over areas and textures)",
                          P.geometries, P.views);
  if (Status s = simple(an.table4, "SELECT g, v, AVG(cm) FROM cell WHERE l = 'diffused' GROUP BY g, v", P.views); !s)
    return s.error();

  // Wilcoxon: each texture against the first texture level, per geometry and condition, paired
  // by participant.
  {
    Query q(db.h, std::string(kParticipantCells) + "SELECT participant, g, x, l, a, v, m FROM pc");
    if (!q.ok()) return fail("read the ratings for the tests");
    q.bind(1, P.hash);
    q.bind(2, only_finished);
    std::map<std::string, std::map<std::string, double>> by;  // condition+texture -> participant -> mean
    while (q.row()) by[q.text(1) + "|" + q.text(3) + "|" + q.text(4) + "|" + q.text(5) + "|" + q.text(2)][q.text(0)] = q.num(6);
    for (const auto& g : P.geometries)
      for (const auto& part : P.parts)
        for (const auto& l : part.lightings)
          for (const auto& a : part.areas)
            for (size_t xi = 1; xi < P.textures.size(); ++xi) {
              const std::string key = g + "|" + l + "|" + a + "|" + part.view + "|";
              const auto& base = by[key + P.textures[0]];
              const auto& tex = by[key + P.textures[xi]];
              std::vector<double> xs, ys;
              for (const auto& [person, v] : tex) {
                auto it = base.find(person);
                if (it != base.end()) {
                  xs.push_back(v);
                  ys.push_back(it->second);
                }
              }
              if (xs.empty()) continue;
              TestRow t{g, P.textures[xi], l, a, part.view, wilcoxon_signed_rank(xs, ys), xs.size(), 1};
              an.tests.push_back(t);
            }
    std::vector<double> ps;
    for (const TestRow& t : an.tests) ps.push_back(t.w.p);
    const std::vector<double> adj = holm(ps);
    for (size_t i = 0; i < an.tests.size(); ++i) an.tests[i].p_holm = adj[i];
  }

  // Incomplete data: cells with fewer participants than the fullest cell; unfinished sessions.
  {
    Query q(db.h, std::string(kParticipantCells) + "SELECT g, x, l, a, v, n FROM cell");
    if (!q.ok()) return fail("count the cells");
    q.bind(1, P.hash);
    q.bind(2, only_finished);
    std::vector<std::pair<std::string, int64_t>> counts;
    int64_t most = 0;
    while (q.row()) {
      counts.push_back({q.text(0) + " / " + q.text(1) + " / " + q.text(2) + " / " + q.text(3) + " / " + q.text(4), q.i64(5)});
      most = std::max(most, q.i64(5));
    }
    // Cells of the protocol with no data at all count too.
    std::set<std::string> present;
    for (const auto& c : counts) present.insert(c.first);
    for (const auto& g : P.geometries)
      for (const auto& x : P.textures)
        for (const auto& part : P.parts)
          for (const auto& l : part.lightings)
            for (const auto& a : part.areas) {
              const std::string name = g + " / " + x + " / " + l + " / " + a + " / " + part.view;
              if (!present.count(name)) counts.push_back({name, 0});
            }
    for (const auto& [name, n] : counts)
      if (n < most) an.incomplete_cells.push_back(name + ": " + std::to_string(n) + " of " + std::to_string(most) + " participants");
    std::sort(an.incomplete_cells.begin(), an.incomplete_cells.end());
  }
  {
    Query q(db.h,
            "SELECT s.participant_id, s.number, s.status, (SELECT COUNT(*) FROM response r WHERE r.session_id = s.id), "
            "(SELECT COUNT(*) FROM trial t WHERE t.session_id = s.id) FROM session s JOIN protocol p ON p.id = s.protocol_id "
            "WHERE p.hash = ?1 AND s.status <> 'finished' ORDER BY s.participant_id, s.number");
    if (!q.ok()) return fail("list the sessions");
    q.bind(1, P.hash);
    while (q.row())
      an.unfinished_participants.push_back(q.text(0) + " (session " + std::to_string(q.i64(1)) + ": " + q.text(2) + ", " +
                                           std::to_string(q.i64(3)) + " of " + std::to_string(q.i64(4)) + " answered)");
  }
  {
    Query q(db.h,
            "SELECT COUNT(*) FROM response r JOIN session s ON s.id = r.session_id JOIN protocol p ON p.id = s.protocol_id "
            "WHERE p.hash = ?1 AND (?2 = 0 OR s.status = 'finished')");
    q.bind(1, P.hash);
    q.bind(2, only_finished);
    if (q.row()) an.responses = size_t(q.i64(0));
  }
  return an;
}

}  // namespace lucent::analysis
