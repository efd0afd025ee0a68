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
  const std::string text = ss.str();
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
  if (quoted) return Error::bad_input(path.string() + ": line " + std::to_string(row_line) + ": a quoted field never ends");
  if (any || !field.empty() || !row.empty()) end_row();
  if (t.header.empty()) return Error::bad_input(path.string() + ": the file is empty (it needs a header line)");
  return t;
}

bool protocol_has(const Protocol& p, const Condition& c) {
  auto in = [](const std::vector<std::string>& v, const std::string& x) { return std::find(v.begin(), v.end(), x) != v.end(); };
  if (!in(p.geometries, c.geometry) || !in(p.textures, c.texture)) return false;
  for (const ConditionGroup& g : p.parts)
    if (g.view == c.view && in(g.lightings, c.lighting) && in(g.areas, c.area)) return true;
  return false;
}

Result<std::vector<Store::ImportRow>> read_responses(const Protocol& p, const std::filesystem::path& path) {
  Result<CsvTable> t = read_csv(path);
  if (!t) return t.error();
  const std::string src = path.string();
  std::map<std::string, int> col;
  for (size_t i = 0; i < t->header.size(); ++i) {
    std::string h = t->header[i];
    h.erase(std::remove_if(h.begin(), h.end(), [](unsigned char ch) { return std::isspace(ch); }), h.end());
    if (i == 0 && h.rfind("\xEF\xBB\xBF", 0) == 0) h = h.substr(3);  // a spreadsheet's byte-order mark
    col[h] = int(i);
  }
  for (const char* need : {"participant", "geometry", "texture", "lighting", "area", "view", "rating"})
    if (!col.count(need))
      return Error::bad_input(src + ": line 1: the header has no '" + need +
                              "' column (expected participant,geometry,texture,lighting,area,view,rating"
                              "[,trial][,timestamp][,rt_ms])");
  for (const auto& [name, _] : col)
    if (name != "participant" && name != "geometry" && name != "texture" && name != "lighting" && name != "area" &&
        name != "view" && name != "rating" && name != "trial" && name != "timestamp" && name != "rt_ms")
      return Error::bad_input(src + ": line 1: unknown column '" + name + "'");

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
    auto get = [&](const char* name) -> std::string {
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
    row.condition = {get("geometry"), get("texture"), get("lighting"), get("area"), get("view")};
    if (row.participant.empty()) problems.push_back(at + "the participant is empty");
    struct {
      const char* factor;
      const std::vector<std::string>& levels;
      const std::string& value;
    } checks[] = {{"geometry", p.geometries, row.condition.geometry}, {"texture", p.textures, row.condition.texture},
                  {"lighting", p.lightings, row.condition.lighting},  {"area", p.areas, row.condition.area},
                  {"view", p.views, row.condition.view}};
    bool levels = true;
    for (const auto& c : checks)
      if (!level_ok(c.levels, c.value)) {
        problems.push_back(at + "unknown " + c.factor + " '" + c.value + "'");
        levels = false;
      }
    if (levels && !protocol_has(p, row.condition))
      problems.push_back(at + "the condition " + row.condition.describe() + " is not part of the protocol");
    const std::string rating = get("rating");
    char* end = nullptr;
    const long v = std::strtol(rating.c_str(), &end, 10);
    if (rating.empty() || *end != '\0' || !p.valid_rating(int(v)))
      problems.push_back(at + "rating '" + rating + "' is not on the scale (" + std::to_string(p.min_rating()) + " to " +
                         std::to_string(p.max_rating()) + ")");
    row.rating = int(v);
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
    if (++cell_count[row.participant + "\n" + row.condition.describe()] > p.repetitions)
      problems.push_back(at + "participant '" + row.participant + "' rates " + row.condition.describe() +
                         " more often than the protocol's " + std::to_string(p.repetitions) + " repetition(s)");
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
