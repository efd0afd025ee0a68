#include "analysis/design.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace lucent::analysis {

namespace {

using experiment::Condition;
using experiment::Method;
using experiment::Protocol;

void fill(Cell& c, const std::vector<double>& per_participant) {
  if (per_participant.empty()) return;
  c.stats = describe(per_participant);
  c.value = c.stats.mean;
}

// Per participant and cell: the mean of their answers (repetitions and reruns averaged first).
struct Cells {
  std::map<std::string, std::map<size_t, std::pair<double, int>>> sums;  // cell -> person -> (sum, n)
  void add(const std::string& cell, size_t person, double v) {
    auto& e = sums[cell][person];
    e.first += v;
    ++e.second;
  }
  std::vector<double> means(const std::string& cell) const {
    std::vector<double> out;
    auto it = sums.find(cell);
    if (it == sums.end()) return out;
    for (const auto& [p, e] : it->second) out.push_back(e.first / e.second);
    return out;
  }
};

Status factor_means(const Protocol& P, const std::vector<experiment::StoreReader::Answer>& answers,
                    const std::unordered_map<int64_t, size_t>& who, const std::vector<std::string>& group, Analysis& an) {
  for (const std::string& f : group) {
    if (!P.factor(f))
      return Error::bad_input("--by: '" + f + "' is not a factor of " + P.name).with_setting("by");
    if (P.method == Method::Paired && f == P.paired.factor)
      return Error::bad_input("--by: '" + f + "' is the compared factor; its analysis is the paired tables").with_setting("by");
  }
  const experiment::Factor& f1 = *P.factor(group[0]);
  const experiment::Factor* f2 = group.size() > 1 ? P.factor(group[1]) : nullptr;
  Cells cells;
  for (const auto& a : answers) {
    auto p = who.find(a.session_id);
    if (p == who.end() || !a.value) continue;
    cells.add(a.condition.level(f1.name) + "\n" + (f2 ? a.condition.level(f2->name) : ""), p->second, *a.value);
  }
  const std::string what = P.method == Method::Slider ? "slider value" : "rating";
  Table t = make_table("by_" + f1.name + (f2 ? "_" + f2->name : ""),
                       "Mean " + what + " by " + f1.name + (f2 ? " and " + f2->name : ""), f1.levels,
                       f2 ? f2->levels : std::vector<std::string>{"mean"});
  t.intervals = true;
  t.note = "Each participant's answers in a cell are averaged first; a cell is the mean over participants, with its "
           "95 % t interval (n and SD in the CSV)." + std::string(f2 ? " The largest of each row is marked (ties all)." : "");
  for (size_t r = 0; r < f1.levels.size(); ++r)
    for (size_t c = 0; c < t.columns.size(); ++c)
      fill(t.cells[r][c], cells.means(f1.levels[r] + "\n" + (f2 ? f2->levels[c] : "")));
  if (f2) mark_row_max(t);
  an.design_tables.push_back(std::move(t));
  return {};
}

void paired_tables(const Protocol& P, const std::vector<experiment::StoreReader::Answer>& answers,
                   const std::unordered_map<int64_t, size_t>& who, Analysis& an) {
  const experiment::Factor& f = *P.factor(P.paired.factor);
  const size_t n = f.levels.size();
  auto index = [&](const std::string& l) { return size_t(std::find(f.levels.begin(), f.levels.end(), l) - f.levels.begin()); };
  std::vector<std::vector<double>> wins(n, std::vector<double>(n, 0.0));
  struct PairCount {
    size_t n = 0, a = 0;
  };
  std::vector<std::string> order;                  // group + pair rows, first seen
  std::map<std::string, PairCount> by_row;
  size_t shown = 0, second_chosen = 0;
  std::set<std::string> groups;
  for (const auto& a : answers) {
    if (!who.count(a.session_id) || a.choice.empty()) continue;
    Condition rest = a.condition;
    rest.set(f.name, "");
    std::string g;
    for (const auto& [k, v] : rest.all())
      if (k != f.name) g += (g.empty() ? "" : " / ") + v;
    groups.insert(g);
  }
  for (const auto& a : answers) {
    if (!who.count(a.session_id) || a.choice.empty()) continue;
    const std::string pair = a.condition.level(f.name);
    const size_t bar = pair.find('|');
    const std::string la = pair.substr(0, bar), lb = pair.substr(bar + 1);
    const size_t ia = index(la), ib = index(lb);
    if (ia >= n || ib >= n) continue;
    const bool chose_a = a.choice == la;
    wins[chose_a ? ia : ib][chose_a ? ib : ia] += 1;
    std::string g;
    for (const auto& [k, v] : a.condition.all())
      if (k != f.name) g += (g.empty() ? "" : " / ") + v;
    const std::string row = (groups.size() > 1 ? g + ": " : "") + la + " vs " + lb;
    if (!by_row.count(row)) order.push_back(row);
    PairCount& pc = by_row[row];
    ++pc.n;
    pc.a += chose_a ? 1 : 0;
    ++shown;
    second_chosen += a.choice == a.second ? 1 : 0;
  }
  // Rows in the protocol's order of conditions.
  std::vector<std::string> sorted;
  for (const experiment::ConditionGroup& part : P.parts)
    for (const Condition& c : part.conditions) {
      const std::string pair = c.level(f.name);
      const size_t bar = pair.find('|');
      std::string g;
      for (const auto& [k, v] : c.all())
        if (k != f.name) g += (g.empty() ? "" : " / ") + v;
      const std::string row = (groups.size() > 1 ? g + ": " : "") + pair.substr(0, bar) + " vs " + pair.substr(bar + 1);
      if (by_row.count(row) && std::find(sorted.begin(), sorted.end(), row) == sorted.end()) sorted.push_back(row);
    }
  order = sorted;
  std::vector<std::string> rows = order;
  rows.push_back("position: the second (right) chosen");
  Table props = make_table("paired_proportions", "Paired comparison: how often the first-named level was chosen", rows,
                           {"proportion"});
  props.note = "\"" + P.paired.question + "\" Each row counts every comparison of the pair (all participants); the "
               "interval is the exact (Clopper-Pearson) 95 % binomial interval. The last row is the position bias "
               "(0.5: none).";
  props.decimals = 3;
  props.intervals = true;
  auto put = [&](Cell& c, size_t k, size_t total) {
    if (!total) return;
    c.value = double(k) / double(total);
    const Interval iv = clopper_pearson(k, total);
    c.stats.n = total;
    c.stats.mean = *c.value;
    c.stats.ci_lo = iv.lo;
    c.stats.ci_hi = iv.hi;
  };
  for (size_t r = 0; r < order.size(); ++r) put(props.cells[r][0], by_row[order[r]].a, by_row[order[r]].n);
  put(props.cells[order.size()][0], second_chosen, shown);
  an.design_tables.push_back(std::move(props));

  bool smoothed = false;
  const std::vector<double> thurstone = thurstone_case_v(wins), bt = bradley_terry(wins, &smoothed);
  std::vector<std::string> level_rows;
  for (size_t i = 0; i < n; ++i) {
    double chosen = 0, total = 0;
    for (size_t j = 0; j < n; ++j) chosen += wins[i][j], total += wins[i][j] + wins[j][i];
    level_rows.push_back(f.levels[i] + " (chosen " + std::to_string(long(chosen)) + " of " + std::to_string(long(total)) + ")");
  }
  Table scale = make_table("paired_scale", "Paired comparison: scale values per level of " + f.name, level_rows,
                           {"Thurstone Case V", "Bradley-Terry log worth"});
  scale.note = "Pooled over participants and conditions. Thurstone Case V in units of the SD of a difference "
               "(proportions of 0 or 1 clamped to 1/(2n)); Bradley-Terry maximum-likelihood log worths; both of mean 0." +
               std::string(smoothed ? " A level was never (or always) chosen: 0.5 was added to each pair's wins each way "
                                      "for Bradley-Terry, whose estimate is otherwise infinite." : "");
  for (size_t i = 0; i < n; ++i) {
    double chosen = 0, total = 0;
    for (size_t j = 0; j < n; ++j) chosen += wins[i][j], total += wins[i][j] + wins[j][i];
    if (total <= 0) continue;
    (void)chosen;
    scale.cells[i][0].value = thurstone[i];
    scale.cells[i][1].value = bt[i];
  }
  scale.decimals = 3;
  an.design_tables.push_back(std::move(scale));
}

void matching_tables(const Protocol& P, const std::vector<experiment::StoreReader::Answer>& answers,
                     const std::map<int64_t, std::map<std::string, double>>& params,
                     const std::unordered_map<int64_t, size_t>& who, Analysis& an) {
  std::vector<std::string> rows, cols;
  std::map<std::string, Cells> per_param;
  std::set<std::string> seen;
  for (const experiment::ConditionGroup& g : P.parts)
    for (const Condition& c : g.conditions)
      if (seen.insert(c.describe()).second) rows.push_back(c.describe());
  for (const experiment::MatchParameter& m : P.matching.parameters) cols.push_back(m.name);
  for (const auto& a : answers) {
    auto p = who.find(a.session_id);
    auto found = params.find(a.response_id);
    if (p == who.end() || found == params.end()) continue;
    for (const auto& [name, v] : found->second) per_param[name].add(a.condition.describe(), p->second, v);
  }
  Table t = make_table("matching", "Method of adjustment: the mean matched parameters per condition", rows, cols);
  t.intervals = true;
  t.note = "Each participant's matches of a condition are averaged first; a cell is the mean over participants with "
           "its 95 % t interval.";
  t.decimals = 3;
  for (size_t r = 0; r < rows.size(); ++r)
    for (size_t c = 0; c < cols.size(); ++c) fill(t.cells[r][c], per_param[cols[c]].means(rows[r]));
  an.design_tables.push_back(std::move(t));
}

}  // namespace

Status design_tables(const experiment::StoreReader& db, Analysis& an, const AnalysisOptions& options,
                     const std::unordered_map<int64_t, size_t>& who, const std::vector<std::string>& people) {
  const Protocol& P = an.protocol;
  Result<std::vector<experiment::StoreReader::Answer>> answers = db.answers(P.hash);
  if (!answers) return answers.error();
  if (!an.paper_tables) {
    std::set<size_t> active;
    an.responses = 0;
    std::map<std::string, std::set<size_t>> cell_people;
    for (const auto& a : *answers)
      if (auto p = who.find(a.session_id); p != who.end()) {
        ++an.responses;
        active.insert(p->second);
        cell_people[a.condition.key()].insert(p->second);
      }
    an.participants = active.size();
    size_t most = 0;
    for (const auto& [k, s] : cell_people) most = std::max(most, s.size());
    for (const experiment::ConditionGroup& g : P.parts)
      for (const Condition& c : g.conditions) {
        const size_t k = cell_people.count(c.key()) ? cell_people[c.key()].size() : 0;
        if (k < most)
          an.incomplete_cells.push_back(c.describe() + ": " + std::to_string(k) + " of " + std::to_string(most) + " participants");
      }
    std::sort(an.incomplete_cells.begin(), an.incomplete_cells.end());
  }
  (void)people;

  if (P.method == Method::Rating || P.method == Method::Slider) {
    std::vector<std::vector<std::string>> groups = options.by;
    if (groups.empty() && !an.paper_tables)
      for (const experiment::Factor& f : P.factors) groups.push_back({f.name});
    for (const auto& g : groups) {
      if (g.empty() || g.size() > 2) return Error::bad_input("--by: one factor or two (\"lighting\" or \"geometry,texture\")").with_setting("by");
      if (Status s = factor_means(P, *answers, who, g, an); !s) return s;
    }
  } else if (!options.by.empty()) {
    return Error::bad_input(std::string("--by: the ") + experiment::method_name(P.method) +
                            " method has its own tables; --by is for ratings and slider values").with_setting("by");
  }
  if (P.method == Method::Paired) paired_tables(P, *answers, who, an);
  if (P.method == Method::Matching) {
    Result<std::map<int64_t, std::map<std::string, double>>> params = db.parameters(P.hash);
    if (!params) return params.error();
    matching_tables(P, *answers, *params, who, an);
  }

  // Counterbalancing: live participants (gui and headless first sessions) per Latin-square row.
  Result<std::vector<experiment::StoreReader::SessionSummary>> sessions = db.sessions(P.hash);
  if (!sessions) return sessions.error();
  const int rows = P.latin_rows();
  if (rows > 1) {
    std::vector<int> count(size_t(rows), 0);
    int live = 0, other = 0;
    for (const auto& s : *sessions) {
      if (s.number != 1) continue;
      if (s.kind != "gui" && s.kind != "headless") {
        ++other;
        continue;
      }
      ++live;
      ++count[size_t(((s.latin_row % rows) + rows) % rows)];
    }
    const int lo = *std::min_element(count.begin(), count.end()), hi = *std::max_element(count.begin(), count.end());
    an.balanced = lo == hi;
    std::string list;
    for (size_t r = 0; r < count.size(); ++r) list += (r ? ", " : "") + std::to_string(count[r]);
    if (live == 0) an.balance = "no live sessions yet (the Latin-square rows count gui and headless sessions only).";
    else an.balance = std::to_string(live) + " live participant(s) on " + std::to_string(rows) + " Latin-square rows (" + list +
                 "): " + (an.balanced ? "balanced." : "the block order is unbalanced; " + std::to_string(rows * hi - live) +
                                                          " more participant(s) on the short rows balance it.");
    if (other) an.balance += " " + std::to_string(other) + " simulated or imported session(s) are not counted.";
  }

  Result<std::map<std::string, std::map<std::string, std::string>>> info = db.participant_info(P.hash);
  if (!info) return info.error();
  an.info = *info;
  for (const experiment::InfoField& f : P.participant_info) an.info_fields.push_back(f.name);
  return {};
}

}  // namespace lucent::analysis
