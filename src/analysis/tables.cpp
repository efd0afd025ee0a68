#include "analysis/tables.h"

#include "analysis/design.h"
#include "experiment/store.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>

namespace lucent::analysis {

namespace {

size_t index_of(const std::vector<std::string>& v, const std::string& s) {
  return size_t(std::find(v.begin(), v.end(), s) - v.begin());
}

}  // namespace

Table make_table(std::string id, std::string title, std::vector<std::string> rows, std::vector<std::string> cols) {
  Table t;
  t.id = std::move(id);
  t.title = std::move(title);
  t.rows = std::move(rows);
  t.columns = std::move(cols);
  t.cells.assign(t.rows.size(), std::vector<Cell>(t.columns.size()));
  return t;
}

void mark_row_max(Table& t) {
  // A tie is what a reader sees as one: equal at the printed decimals (the sums behind two means
  // may differ in their last bits).
  const double unit = std::pow(10.0, double(t.decimals));
  for (auto& row : t.cells) {
    double best = -1e300;
    int n = 0;
    for (const Cell& c : row)
      if (c.value) {
        best = std::max(best, std::round(*c.value * unit));
        ++n;
      }
    if (n < 2) continue;
    for (Cell& c : row) c.marked = c.value && std::round(*c.value * unit) == best;
  }
}

namespace {

// Tables 1-4 of the 2023 paper, with the per-cell statistics, the Wilcoxon tests and the
// incomplete cells, from the sums per session and condition.
Status paper_tables(const experiment::StoreReader& db, Analysis& an,
                    const std::unordered_map<int64_t, size_t>& session_person, const std::vector<std::string>& people,
                    int only_finished) {
  const experiment::Protocol& P = an.protocol;
  // Conditions -> their place in the protocol's factor orders.
  struct Where {
    size_t g, x, l, a, v;
  };
  std::unordered_map<int64_t, Where> conditions;
  {
    Result<std::vector<experiment::StoreReader::StoredCondition>> stored = db.conditions();
    if (!stored) return stored.error();
    for (const auto& sc : *stored) {
      const experiment::Condition& c = sc.condition;
      const Where w{index_of(P.geometries, c.geometry), index_of(P.textures, c.texture), index_of(P.lightings, c.lighting),
                    index_of(P.areas, c.area), index_of(P.views, c.view)};
      if (w.g < P.geometries.size() && w.x < P.textures.size() && w.l < P.lightings.size() && w.a < P.areas.size() &&
          w.v < P.views.size())
        conditions[sc.id] = w;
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
    Result<std::vector<experiment::StoreReader::CellSum>> sums = db.cell_sums(P.hash, only_finished != 0);
    if (!sums) return sums.error();
    for (const auto& cs : *sums) {
      auto person = session_person.find(cs.session_id);
      auto where = conditions.find(cs.condition_id);
      if (person == session_person.end() || where == conditions.end()) continue;
      const size_t k = person->second * ncell + cell_of(where->second);
      sum[k] += cs.sum;
      count[k] += int(cs.count);
      an.responses += size_t(cs.count);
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
  an.table1 = make_table("table1", "Table 1. Mean rating per sample, lighting and area (fixed view)", rows1, cols1);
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
  an.table2 = make_table("table2", "Table 2. Mean rating per area (fixed view; over lightings and textures)",
                          P.geometries, P.areas);
  an.table3 = make_table("table3", "Table 3. Mean rating per lighting (fixed view; over areas and textures)",
                          P.geometries, P.lightings);
  an.table4 = make_table("table4", "Table 4. Mean rating per view (diffused lighting; over areas and textures)",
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
  return {};
}

}  // namespace

Result<Analysis> analyze(const std::filesystem::path& path, const AnalysisOptions& options) {
  Result<std::unique_ptr<experiment::StoreReader>> reader = experiment::StoreReader::open(path);
  if (!reader) return reader.error();
  const experiment::StoreReader& db = **reader;

  Analysis an;
  an.complete_only = options.complete_only;
  if (options.protocol) {
    Result<experiment::Protocol> p = experiment::load_protocol(*options.protocol);
    if (!p) return p.error();
    an.protocol = std::move(p).value();
  } else {
    Result<std::vector<experiment::StoreReader::StoredProtocol>> stored = db.protocols();
    if (!stored) return stored.error();
    struct Found {
      std::string first, second, csv;
    };
    std::vector<Found> found;
    for (const auto& sp : *stored) found.push_back({sp.text, sp.name, sp.conditions_csv});
    if (found.empty()) return Error::bad_input(path.string() + ": holds no sessions yet");
    if (found.size() > 1) {
      std::string names;
      for (const auto& f : found) names += (names.empty() ? "" : ", ") + f.second;
      return Error::bad_input(path.string() + ": holds several protocols (" + names + "); choose one").with_setting("protocol");
    }
    Result<experiment::Protocol> p =
        experiment::parse_protocol(found[0].first, path.string() + " (stored protocol)", {},
                                   found[0].csv.empty() ? std::nullopt : std::optional<std::string>(found[0].csv));
    if (!p) return p.error();
    an.protocol = std::move(p).value();
  }
  const experiment::Protocol& P = an.protocol;
  const int only_finished = options.complete_only ? 1 : 0;

  // Sessions of this protocol -> participant index; unfinished ones are listed.
  std::unordered_map<int64_t, size_t> session_person;
  std::vector<std::string> people;
  {
    Result<std::vector<experiment::StoreReader::SessionSummary>> sessions = db.sessions(P.hash);
    if (!sessions) return sessions.error();
    std::map<std::string, size_t> index;
    for (const auto& s : *sessions) {
      const std::string& who = s.participant;
      if (s.status != "finished")
        an.unfinished_participants.push_back(who + " (session " + std::to_string(s.number) + ": " + s.status + ", " +
                                             std::to_string(s.answered) + " of " + std::to_string(s.trials) + " answered)");
      if (only_finished && s.status != "finished") continue;
      auto [it, fresh] = index.try_emplace(who, people.size());
      if (fresh) people.push_back(who);
      session_person[s.id] = it->second;
    }
  }
  an.paper_tables = options.preset == "paper2023" || (options.preset == "auto" && P.paper_design());
  if (an.paper_tables && !P.paper_design())
    return Error::bad_input("--preset paper2023: " + P.name + " is not the 2023 paper's design (its factors geometry, "
                            "texture, lighting, area and view, rated on a scale)").with_setting("preset");
  if (an.paper_tables)
    if (Status s = paper_tables(db, an, session_person, people, only_finished); !s) return s.error();
  if (Status s = design_tables(db, an, options, session_person, people); !s) return s.error();
  return an;
}

}  // namespace lucent::analysis
