#include "experiment/responses_csv.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace lucent::experiment {

Result<CsvTable> read_csv(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error::bad_input(path.string() + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_csv(ss.str(), path.string());
}

Result<CsvTable> parse_csv(const std::string& text, const std::string& source) {
  CsvTable t;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, any = false;
  int line = 1, row_line = 1;
  auto end_row = [&]() {
    row.push_back(field);
    field.clear();
    const bool blank = row.size() == 1 && row[0].empty();
    if (!blank) {
      if (t.header.empty()) {
        t.header = row;
      } else {
        t.rows.push_back(row);
        t.lines.push_back(row_line);
      }
    }
    row.clear();
    any = false;
  };
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (!any) {
      row_line = line;
      any = true;
    }
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        if (c == '\n') ++line;
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      row.push_back(field);
      field.clear();
    } else if (c == '\r') {
      // part of CRLF
    } else if (c == '\n') {
      end_row();
      ++line;
    } else {
      field += c;
    }
  }
  if (quoted) return Error::bad_input(source + ": line " + std::to_string(row_line) + ": a quoted field never ends");
  if (any || !field.empty() || !row.empty()) end_row();
  if (t.header.empty()) return Error::bad_input(source + ": the file is empty (it needs a header line)");
  for (std::string& h : t.header) {
    h.erase(std::remove_if(h.begin(), h.end(), [](unsigned char ch) { return std::isspace(ch); }), h.end());
    if (&h == &t.header.front() && h.rfind("\xEF\xBB\xBF", 0) == 0) h = h.substr(3);  // a spreadsheet's byte-order mark
  }
  return t;
}

bool protocol_has(const Protocol& p, const Condition& c) {
  const std::string key = c.key();
  for (const ConditionGroup& g : p.parts)
    for (const Condition& x : g.conditions)
      if (x.key() == key) return true;
  return false;
}

Result<std::vector<Store::ImportRow>> read_responses(const Protocol& p, const std::filesystem::path& path) {
  const std::string src = path.string();
  if (p.method == Method::Paired || p.method == Method::Matching)
    return Error::bad_input(src + ": " + p.name + " is a " + method_name(p.method) +
                            " protocol; files of ratings or slider values are what can be imported");
  Result<CsvTable> t = read_csv(path);
  if (!t) return t.error();
  const std::string answer = p.method == Method::Slider ? "value" : "rating";
  std::map<std::string, int> col;
  for (size_t i = 0; i < t->header.size(); ++i) col[t->header[i]] = int(i);
  std::string expected = "participant";
  for (const Factor& f : p.factors) expected += "," + f.name;
  expected += "," + answer + "[,trial][,timestamp][,rt_ms]";
  std::vector<std::string> need = {"participant"};
  for (const Factor& f : p.factors) need.push_back(f.name);
  need.push_back(answer);
  for (const std::string& n : need)
    if (!col.count(n))
      return Error::bad_input(src + ": line 1: the header has no '" + n + "' column (expected " + expected + ")");
  for (const auto& [name, _] : col)
    if (std::find(need.begin(), need.end(), name) == need.end() && name != "trial" && name != "timestamp" && name != "rt_ms")
      return Error::bad_input(src + ": line 1: unknown column '" + name + "' (expected " + expected + ")");

  std::map<std::string, int> repetitions;  // the protocol's condition keys -> their part's repetitions
  for (const ConditionGroup& g : p.parts)
    for (const Condition& c : g.conditions) repetitions[c.key()] = g.repetitions;
  std::vector<std::string> problems;
  std::vector<Store::ImportRow> rows;
  std::map<std::string, int> cell_count;  // participant + condition -> rows
  auto level_ok = [&](const std::vector<std::string>& levels, const std::string& v) {
    return std::find(levels.begin(), levels.end(), v) != levels.end();
  };
  for (size_t i = 0; i < t->rows.size(); ++i) {
    const auto& r = t->rows[i];
    const int line = t->lines[i];
    const std::string at = "line " + std::to_string(line) + ": ";
    auto get = [&](const std::string& name) -> std::string {
      const int c = col[name];
      return size_t(c) < r.size() ? r[size_t(c)] : std::string();
    };
    if (r.size() != t->header.size()) {
      problems.push_back(at + std::to_string(r.size()) + " fields, the header has " + std::to_string(t->header.size()));
      continue;
    }
    Store::ImportRow row;
    row.line = line;
    row.participant = get("participant");
    if (row.participant.empty()) problems.push_back(at + "the participant is empty");
    bool levels = true;
    for (const Factor& f : p.factors) {
      const std::string v = get(f.name.c_str());
      if (!level_ok(f.levels, v)) {
        problems.push_back(at + "unknown " + f.name + " '" + v + "'");
        levels = false;
      }
      row.condition.set(f.name, v);
    }
    const auto known = repetitions.find(row.condition.key());
    if (levels && known == repetitions.end())
      problems.push_back(at + "the condition " + row.condition.describe() + " is not part of the protocol");
    char* end = nullptr;
    if (p.method == Method::Slider) {
      const std::string value = get("value");
      const double x = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !(x >= p.slider.min && x <= p.slider.max))
        problems.push_back(at + "value '" + value + "' is not on the slider (" + std::to_string(p.slider.min) + " to " +
                           std::to_string(p.slider.max) + ")");
      row.value = x;
    } else {
      const std::string rating = get("rating");
      const long v = std::strtol(rating.c_str(), &end, 10);
      if (rating.empty() || *end != '\0' || !p.valid_rating(int(v)))
        problems.push_back(at + "rating '" + rating + "' is not on the scale (" + std::to_string(p.min_rating()) + " to " +
                           std::to_string(p.max_rating()) + ")");
      row.rating = int(v);
    }
    if (col.count("trial") && !get("trial").empty()) {
      const std::string tr = get("trial");
      const long ti = std::strtol(tr.c_str(), &end, 10);
      if (*end != '\0' || ti < 0) problems.push_back(at + "trial '" + tr + "' is not a whole number >= 0");
      row.trial = int(ti);
    }
    if (col.count("timestamp")) row.timestamp = get("timestamp");
    if (col.count("rt_ms") && !get("rt_ms").empty()) {
      const std::string rt = get("rt_ms");
      const double x = std::strtod(rt.c_str(), &end);
      if (*end != '\0' || !(x >= 0)) problems.push_back(at + "rt_ms '" + rt + "' is not a time in milliseconds");
      row.rt_ms = x;
    }
    const int reps = known == repetitions.end() ? p.repetitions : known->second;
    if (++cell_count[row.participant + "\n" + row.condition.describe()] > reps)
      problems.push_back(at + "participant '" + row.participant + "' rates " + row.condition.describe() +
                         " more often than the protocol's " + std::to_string(reps) + " repetition(s)");
    rows.push_back(std::move(row));
  }
  if (!problems.empty()) {
    std::string m = src + ": " + std::to_string(problems.size()) + " problem(s); nothing was imported:";
    for (size_t i = 0; i < problems.size() && i < 20; ++i) m += "\n  " + problems[i];
    if (problems.size() > 20) m += "\n  ... and " + std::to_string(problems.size() - 20) + " more";
    return Error::bad_input(m);
  }
  return rows;
}

}  // namespace lucent::experiment
