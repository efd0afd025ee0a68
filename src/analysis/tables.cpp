#include "analysis/tables.h"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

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

  // Sessions of this protocol -> participant index; unfinished ones are listed.
  std::unordered_map<int64_t, size_t> session_person;
  std::vector<std::string> people;
  {
    Query q(db.h,
            "SELECT s.id, s.participant_id, s.status, s.number, (SELECT COUNT(*) FROM response r WHERE r.session_id = s.id), "
            "(SELECT COUNT(*) FROM trial t WHERE t.session_id = s.id) FROM session s JOIN protocol p ON p.id = s.protocol_id "
            "WHERE p.hash = ?1 ORDER BY s.participant_id, s.number");
    if (!q.ok()) return fail("list the sessions (is this a Lucent session database?)");
    q.bind(1, P.hash);
    std::map<std::string, size_t> index;
    while (q.row()) {
      const std::string who = q.text(1), status = q.text(2);
      if (status != "finished")
        an.unfinished_participants.push_back(who + " (session " + std::to_string(q.i64(3)) + ": " + status + ", " +
                                             std::to_string(q.i64(4)) + " of " + std::to_string(q.i64(5)) + " answered)");
      if (only_finished && status != "finished") continue;
      auto [it, fresh] = index.try_emplace(who, people.size());
      if (fresh) people.push_back(who);
      session_person[q.i64(0)] = it->second;
    }
  }
  // Conditions -> their place in the protocol's factor orders.
  struct Where {
    size_t g, x, l, a, v;
  };
  std::unordered_map<int64_t, Where> conditions;
  {
    Query q(db.h, "SELECT id, geometry, texture, lighting, area, view FROM condition");
    if (!q.ok()) return fail("read the conditions");
    while (q.row()) {
      const Where w{index_of(P.geometries, q.text(1)), index_of(P.textures, q.text(2)), index_of(P.lightings, q.text(3)),
                    index_of(P.areas, q.text(4)), index_of(P.views, q.text(5))};
      if (w.g < P.geometries.size() && w.x < P.textures.size() && w.l < P.lightings.size() && w.a < P.areas.size() &&
          w.v < P.views.size())
        conditions[q.i64(0)] = w;
    }
  }
  // The SQL step: ratings summed per session and condition, over the covering index
  // response_cell (no join, no text keys), for this protocol's sessions.
  const size_t nl = P.lightings.size(), na = P.areas.size(), nv = P.views.size(), nx = P.textures.size();
  const size_t ncell = P.geometries.size() * nx * nl * na * nv;
  auto cell_of = [&](const Where& w) { return (((w.g * nx + w.x) * nl + w.l) * na + w.a) * nv + w.v; };
  std::vector<double> sum(people.size() * ncell, 0.0);
  std::vector<int> count(people.size() * ncell, 0);
  {
    Query q(db.h,
            "SELECT session_id, condition_id, SUM(rating), COUNT(*) FROM response WHERE session_id IN "
            "(SELECT s.id FROM session s JOIN protocol p ON p.id = s.protocol_id WHERE p.hash = ?1 AND "
            "(?2 = 0 OR s.status = 'finished')) GROUP BY session_id, condition_id");
    if (!q.ok()) return fail("sum the ratings");
    q.bind(1, P.hash);
    q.bind(2, only_finished);
    while (q.row()) {
      auto person = session_person.find(q.i64(0));
      auto where = conditions.find(q.i64(1));
      if (person == session_person.end() || where == conditions.end()) continue;
      const size_t k = person->second * ncell + cell_of(where->second);
      sum[k] += q.num(2);
      count[k] += int(q.i64(3));
      an.responses += size_t(q.i64(3));
    }
  }
  // Each participant's repeated ratings of a cell averaged first (a rerun's too).
  std::vector<std::vector<double>> means(ncell);
  std::vector<std::vector<size_t>> who(ncell);
  for (size_t p = 0; p < people.size(); ++p)
    for (size_t c = 0; c < ncell; ++c)
      if (count[p * ncell + c]) {
        means[c].push_back(sum[p * ncell + c] / count[p * ncell + c]);
        who[c].push_back(p);
      }
  std::set<size_t> active;
  for (size_t c = 0; c < ncell; ++c)
    for (size_t p : who[c]) active.insert(p);
  an.participants = active.size();
  auto cell_mean = [&](size_t g, size_t x, size_t l, size_t a, size_t v) -> std::optional<double> {
    const auto& m = means[cell_of({g, x, l, a, v})];
    if (m.empty()) return std::nullopt;
    double t = 0;
    for (double d : m) t += d;
    return t / double(m.size());
  };
  for (size_t c = 0; c < ncell; ++c) {
    if (means[c].empty()) continue;
    size_t r = c;
    const size_t v = r % nv; r /= nv;
    const size_t a = r % na; r /= na;
    const size_t l = r % nl; r /= nl;
    const size_t x = r % nx; r /= nx;
    an.distributions[P.geometries[r] + "/" + P.textures[x]][P.lightings[l] + "/" + P.areas[a] + "/" + P.views[v]] = means[c];
  }
  const size_t fixed = index_of(P.views, "fixed") < nv ? index_of(P.views, "fixed") : 0;

  // Table 1: geometry x texture by lighting x area, fixed view.
  std::vector<std::string> rows1, cols1;
  for (const auto& g : P.geometries)
    for (const auto& x : P.textures) rows1.push_back(g + " / " + x);
  for (const auto& l : P.lightings)
    for (const auto& a : P.areas) cols1.push_back(l + " / " + a);
  an.table1 = empty_table("table1", "Table 1. Mean rating per sample, lighting and area (fixed view)", rows1, cols1);
  an.table1.note = "A texture's cell is marked when it is higher than the same geometry's no-texture cell.";
  bool one_decimal = true;
  for (size_t g = 0; g < P.geometries.size(); ++g)
    for (size_t x = 0; x < nx; ++x)
      for (size_t l = 0; l < nl; ++l)
        for (size_t a = 0; a < na; ++a) {
          Cell& cell = an.table1.cells[g * nx + x][l * na + a];
          cell.value = cell_mean(g, x, l, a, fixed);
          cell.stats = describe(means[cell_of({g, x, l, a, fixed})]);
          if (cell.value && std::abs(*cell.value * 10 - std::round(*cell.value * 10)) > 1e-9) one_decimal = false;
        }
  for (size_t g = 0; g < P.geometries.size(); ++g)
    for (size_t col = 0; col < cols1.size(); ++col) {
      const Cell& base = an.table1.cells[g * nx][col];
      for (size_t x = 1; x < nx; ++x) {
        Cell& c = an.table1.cells[g * nx + x][col];
        c.marked = c.value && base.value && *c.value > *base.value;
      }
    }
  an.table1.decimals = one_decimal ? 1 : 2;  // "one decimal where the data allow", as in the paper

  // Tables 2-4: means of cell means.
  auto mean_of = [&](auto pick) -> std::optional<double> {
    double t = 0;
    int n = 0;
    for (size_t g = 0; g < P.geometries.size(); ++g)
      for (size_t x = 0; x < nx; ++x)
        for (size_t l = 0; l < nl; ++l)
          for (size_t a = 0; a < na; ++a)
            for (size_t v = 0; v < nv; ++v)
              if (pick(g, x, l, a, v))
                if (auto m = cell_mean(g, x, l, a, v)) t += *m, ++n;
    if (!n) return std::nullopt;
    return t / n;
  };
  an.table2 = empty_table("table2", "Table 2. Mean rating per area (fixed view; over lightings and textures)",
                          P.geometries, P.areas);
  an.table3 = empty_table("table3", "Table 3. Mean rating per lighting (fixed view; over areas and textures)",
                          P.geometries, P.lightings);
  an.table4 = empty_table("table4", "Table 4. Mean rating per view (diffused lighting; over areas and textures)",
                          P.geometries, P.views);
  const size_t diffused = index_of(P.lightings, "diffused");
  for (size_t g0 = 0; g0 < P.geometries.size(); ++g0) {
    for (size_t a0 = 0; a0 < na; ++a0)
      an.table2.cells[g0][a0].value =
          mean_of([&](size_t g, size_t, size_t, size_t a, size_t v) { return g == g0 && a == a0 && v == fixed; });
    for (size_t l0 = 0; l0 < nl; ++l0)
      an.table3.cells[g0][l0].value =
          mean_of([&](size_t g, size_t, size_t l, size_t, size_t v) { return g == g0 && l == l0 && v == fixed; });
    for (size_t v0 = 0; v0 < nv; ++v0)
      an.table4.cells[g0][v0].value =
          mean_of([&](size_t g, size_t, size_t l, size_t, size_t v) { return g == g0 && l == diffused && v == v0; });
  }
  mark_row_max(an.table2);
  mark_row_max(an.table3);
  mark_row_max(an.table4);

  // Wilcoxon: each texture against the first texture level, per geometry and condition, paired
  // by participant; Holm over all of them.
  std::vector<double> base(people.size(), std::nan(""));  // a participant's no-texture mean
  for (size_t g = 0; g < P.geometries.size(); ++g)
    for (const auto& part : P.parts)
      for (const auto& ln : part.lightings)
        for (const auto& an_ : part.areas)
          for (size_t x = 1; x < nx; ++x) {
            const size_t l = index_of(P.lightings, ln), a = index_of(P.areas, an_), v = index_of(P.views, part.view);
            const size_t cb = cell_of({g, 0, l, a, v}), ct = cell_of({g, x, l, a, v});
            for (size_t i = 0; i < who[cb].size(); ++i) base[who[cb][i]] = means[cb][i];
            std::vector<double> xs, ys;
            for (size_t i = 0; i < who[ct].size(); ++i)
              if (const double b = base[who[ct][i]]; !std::isnan(b)) {
                xs.push_back(means[ct][i]);
                ys.push_back(b);
              }
            for (size_t i = 0; i < who[cb].size(); ++i) base[who[cb][i]] = std::nan("");
            if (xs.empty()) continue;
            an.tests.push_back({P.geometries[g], P.textures[x], ln, an_, part.view, wilcoxon_signed_rank(xs, ys), xs.size(), 1});
          }
  std::vector<double> ps;
  for (const TestRow& t : an.tests) ps.push_back(t.w.p);
  const std::vector<double> adj = holm(ps);
  for (size_t i = 0; i < an.tests.size(); ++i) an.tests[i].p_holm = adj[i];

  // Incomplete data: the protocol's cells with fewer participants than the fullest one.
  size_t most = 0;
  for (const auto& w : who) most = std::max(most, w.size());
  for (size_t g = 0; g < P.geometries.size(); ++g)
    for (size_t x = 0; x < nx; ++x)
      for (const auto& part : P.parts)
        for (const auto& l : part.lightings)
          for (const auto& a : part.areas) {
            const size_t n = who[cell_of({g, x, index_of(P.lightings, l), index_of(P.areas, a), index_of(P.views, part.view)})].size();
            if (n < most)
              an.incomplete_cells.push_back(P.geometries[g] + " / " + P.textures[x] + " / " + l + " / " + a + " / " +
                                            part.view + ": " + std::to_string(n) + " of " + std::to_string(most) +
                                            " participants");
          }
  std::sort(an.incomplete_cells.begin(), an.incomplete_cells.end());
  return an;
}

}  // namespace lucent::analysis
