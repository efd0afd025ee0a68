#include "analysis/report.h"


#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "analysis/plots.h"
#include "core/atomic_file.h"
#include "core/version.h"
#include "experiment/session_files.h"
#include "experiment/store.h"

namespace lucent::analysis {

std::string format_value(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

namespace {
std::string full(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else o += c;
  }
  return o;
}
std::string latex_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '_' || c == '&' || c == '%' || c == '#') o += '\\';
    o += c;
  }
  return o;
}
// The tables to print: the paper's four (its preset), then the design's.
std::vector<const Table*> all_tables(const Analysis& a) {
  std::vector<const Table*> t;
  if (a.paper_tables) t = {&a.table1, &a.table2, &a.table3, &a.table4};
  for (const Table& d : a.design_tables) t.push_back(&d);
  return t;
}
std::string p_value(double p) {
  char buf[32];
  std::snprintf(buf, sizeof buf, p < 0.001 ? "%.1e" : "%.3f", p);
  return buf;
}
}  // namespace

std::string tables_csv(const Table& t) {
  std::string s = "row,column,value,marked,n,sd,ci_low,ci_high\n";
  for (size_t r = 0; r < t.rows.size(); ++r)
    for (size_t c = 0; c < t.columns.size(); ++c) {
      const Cell& cell = t.cells[r][c];
      s += csv_field(t.rows[r]) + "," + csv_field(t.columns[c]) + "," + (cell.value ? full(*cell.value) : "") + "," +
           (cell.marked ? "1" : "0") + ",";
      if (cell.stats.n) s += std::to_string(cell.stats.n) + "," + full(cell.stats.sd) + "," + full(cell.stats.ci_lo) + "," + full(cell.stats.ci_hi);
      else s += ",,,";
      s += "\n";
    }
  return s;
}

std::string tests_csv(const Analysis& a) {
  std::string s = "geometry,texture,against,lighting,area,view,pairs,n_nonzero,w_plus,z,p,p_holm,exact,r,rank_biserial\n";
  for (const TestRow& t : a.tests)
    s += t.geometry + "," + t.texture + "," + a.protocol.textures[0] + "," + t.lighting + "," + t.area + "," + t.view + "," +
         std::to_string(t.pairs) + "," + std::to_string(t.w.n) + "," + full(t.w.w_plus) + "," + full(t.w.z) + "," +
         full(t.w.p) + "," + full(t.p_holm) + "," + (t.w.exact ? "1" : "0") + "," + full(t.w.r) + "," +
         full(t.w.rank_biserial) + "\n";
  return s;
}

std::string tables_markdown(const Analysis& a) {
  std::ostringstream o;
  o << "# " << a.protocol.name << " " << a.protocol.version << ": results\n\n"
    << a.participants << " participants, " << a.responses << " responses"
    << (a.complete_only ? " (finished sessions only)" : "") << ". Each participant's repeated ratings of a cell are "
    << "averaged first; a cell is the mean over participants. Marked values are **bold**.\n\n";
  if (!a.balance.empty()) o << "Counterbalancing: " << a.balance << "\n\n";
  for (const Table* tp : all_tables(a)) {
    const Table& t = *tp;
    o << "## " << t.title << "\n\n";
    if (!t.note.empty()) o << t.note << "\n\n";
    o << "| |";
    for (const auto& c : t.columns) o << " " << c << " |";
    o << "\n|---|";
    for (size_t c = 0; c < t.columns.size(); ++c) o << "---:|";
    o << "\n";
    for (size_t r = 0; r < t.rows.size(); ++r) {
      o << "| " << t.rows[r] << " |";
      for (const Cell& c : t.cells[r]) {
        const std::string v = c.value ? format_value(*c.value, t.decimals) : "–";
        const std::string iv = t.intervals && c.value && c.stats.n
                                   ? " [" + format_value(c.stats.ci_lo, t.decimals) + ", " + format_value(c.stats.ci_hi, t.decimals) + "]"
                                   : "";
        o << " " << (c.marked ? "**" + v + "**" : v) << iv << " |";
      }
      o << "\n";
    }
    o << "\n";
  }
  if (a.paper_tables) {
    o << "## Table 1 per cell: n, SD, 95 % confidence interval\n\n| sample | condition | mean | n | SD | 95 % CI |\n|---|---|---:|---:|---:|---|\n";
    for (size_t r = 0; r < a.table1.rows.size(); ++r)
      for (size_t c = 0; c < a.table1.columns.size(); ++c) {
        const Cell& cell = a.table1.cells[r][c];
        if (!cell.value) continue;
        o << "| " << a.table1.rows[r] << " | " << a.table1.columns[c] << " | " << format_value(*cell.value, 2) << " | "
          << cell.stats.n << " | " << format_value(cell.stats.sd, 2) << " | [" << format_value(cell.stats.ci_lo, 2) << ", "
          << format_value(cell.stats.ci_hi, 2) << "] |\n";
      }
    o << "\n## Each texture against " << a.protocol.textures[0]
      << ": Wilcoxon signed-rank tests (paired by participant), Holm-corrected over all " << a.tests.size()
      << " tests\n\n| geometry | texture | condition | pairs | W+ | z | p | p (Holm) | r |\n|---|---|---|---:|---:|---:|---:|---:|---:|\n";
    for (const TestRow& t : a.tests)
      o << "| " << t.geometry << " | " << t.texture << " | " << t.lighting << " / " << t.area << " / " << t.view << " | "
        << t.pairs << " | " << format_value(t.w.w_plus, 1) << " | " << format_value(t.w.z, 2) << " | " << p_value(t.w.p)
        << (t.w.exact ? " (exact)" : "") << " | " << (t.p_holm < 0.05 ? "**" + p_value(t.p_holm) + "**" : p_value(t.p_holm))
        << " | " << format_value(t.w.r, 2) << " |\n";
  }
  o << "\n## Incomplete data\n\n";
  if (a.incomplete_cells.empty() && a.unfinished_participants.empty()) o << "None: every cell has every participant.\n";
  for (const auto& s : a.incomplete_cells) o << "- cell " << s << "\n";
  for (const auto& s : a.unfinished_participants) o << "- unfinished: " << s << "\n";
  return o.str();
}

std::string tables_latex(const Analysis& a) {
  std::ostringstream o;
  o << "% " << a.protocol.name << ": tables (Lucent " << kVersion << "). Needs \\usepackage{xcolor}.\n";
  for (const Table* tp : all_tables(a)) {
    const Table& t = *tp;
    o << "\\begin{table}[ht]\n\\centering\n\\caption{" << latex_escape(t.title) << "}\n\\begin{tabular}{l";
    for (size_t c = 0; c < t.columns.size(); ++c) o << "r";
    o << "}\n\\hline\n";
    for (const auto& c : t.columns) o << " & " << latex_escape(c);
    o << " \\\\\n\\hline\n";
    for (size_t r = 0; r < t.rows.size(); ++r) {
      o << latex_escape(t.rows[r]);
      for (const Cell& c : t.cells[r]) {
        const std::string v = c.value ? format_value(*c.value, t.decimals) : "--";
        o << " & " << (c.marked ? "\\textcolor{red}{" + v + "}" : v);
      }
      o << " \\\\\n";
    }
    o << "\\hline\n\\end{tabular}\n\\end{table}\n\n";
  }
  return o.str();
}

std::string report_html(const Analysis& a, const std::vector<std::string>& svgs) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << html_escape(a.protocol.name)
    << " results</title>\n<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto}table{border-collapse:"
       "collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th:first-child,td:first-child"
       "{text-align:left}.m{color:red;font-weight:bold}svg{max-width:100%;height:auto}</style></head><body>\n";
  o << "<h1>" << html_escape(a.protocol.name) << " " << html_escape(a.protocol.version) << "</h1>\n<p>" << a.participants
    << " participants, " << a.responses << " responses" << (a.complete_only ? " (finished sessions only)" : "")
    << ". Marked values in <span class=\"m\">red</span>. Made by Lucent " << kVersion << ".</p>\n";
  if (!a.balance.empty()) o << "<p>Counterbalancing: " << html_escape(a.balance) << "</p>\n";
  for (const Table* tp : all_tables(a)) {
    const Table& t = *tp;
    o << "<h2>" << html_escape(t.title) << "</h2>\n";
    if (!t.note.empty()) o << "<p>" << html_escape(t.note) << "</p>\n";
    o << "<table><tr><th></th>";
    for (const auto& c : t.columns) o << "<th>" << html_escape(c) << "</th>";
    o << "</tr>\n";
    for (size_t r = 0; r < t.rows.size(); ++r) {
      o << "<tr><td>" << html_escape(t.rows[r]) << "</td>";
      for (const Cell& c : t.cells[r]) {
        const std::string v = c.value ? format_value(*c.value, t.decimals) : "&ndash;";
        const std::string title = c.stats.n ? " title=\"n " + std::to_string(c.stats.n) + ", SD " +
                                                  format_value(c.stats.sd, 2) + ", 95% CI [" + format_value(c.stats.ci_lo, 2) +
                                                  ", " + format_value(c.stats.ci_hi, 2) + "]\""
                                            : "";
        o << "<td" << (c.marked ? " class=\"m\"" : "") << title << ">" << v << "</td>";
      }
      o << "</tr>\n";
    }
    o << "</table>\n";
  }
  if (a.paper_tables) {
    o << "<h2>Rating distributions</h2>\n";
    for (const std::string& svg : svgs) {
      const size_t start = svg.find("<svg");
      o << "<figure>" << (start == std::string::npos ? svg : svg.substr(start)) << "</figure>\n";
    }
    o << "<h2>Each texture against " << html_escape(a.protocol.textures[0])
      << ": Wilcoxon signed-rank, Holm-corrected</h2>\n<table><tr><th>geometry</th><th>texture</th><th>condition</th><th>"
         "pairs</th><th>z</th><th>p</th><th>p (Holm)</th><th>r</th></tr>\n";
    for (const TestRow& t : a.tests)
      o << "<tr><td>" << t.geometry << "</td><td>" << t.texture << "</td><td>" << t.lighting << " / " << t.area << " / "
        << t.view << "</td><td>" << t.pairs << "</td><td>" << format_value(t.w.z, 2) << "</td><td>" << p_value(t.w.p)
        << "</td><td" << (t.p_holm < 0.05 ? " class=\"m\"" : "") << ">" << p_value(t.p_holm) << "</td><td>"
        << format_value(t.w.r, 2) << "</td></tr>\n";
    o << "</table>\n";
  }
  o << "<h2>Incomplete data</h2>\n<ul>\n";
  if (a.incomplete_cells.empty() && a.unfinished_participants.empty()) o << "<li>None.</li>\n";
  for (const auto& s : a.incomplete_cells) o << "<li>cell " << html_escape(s) << "</li>\n";
  for (const auto& s : a.unfinished_participants) o << "<li>unfinished: " << html_escape(s) << "</li>\n";
  o << "</ul>\n</body></html>\n";
  return o.str();
}

Result<std::vector<std::filesystem::path>> write_report(const Analysis& a, const std::vector<std::string>& formats,
                                                        const std::filesystem::path& dir, const std::filesystem::path& db) {
  std::vector<std::filesystem::path> files;
  auto want = [&](const char* f) {
    return std::find(formats.begin(), formats.end(), f) != formats.end() ||
           std::find(formats.begin(), formats.end(), "all") != formats.end();
  };
  if (Status s = ensure_directory(dir); !s) return s.error();
  auto put = [&](const std::string& name, const std::string& text) -> Status {
    if (Status s = write_text_file(dir / name, text); !s) return s;
    files.push_back(dir / name);
    return {};
  };
  if (want("csv")) {
    for (const Table* t : all_tables(a))
      if (Status s = put(t->id + ".csv", tables_csv(*t)); !s) return s.error();
    if (a.paper_tables)
      if (Status s = put("tests.csv", tests_csv(a)); !s) return s.error();
    if (!a.info_fields.empty()) {
      if (Status s = put("participants.tsv", participants_tsv(a)); !s) return s.error();
      if (Status s = put("participants.json", participants_json(a)); !s) return s.error();
    }
  }
  if (want("md"))
    if (Status s = put("tables.md", tables_markdown(a)); !s) return s.error();
  if (want("latex"))
    if (Status s = put("tables.tex", tables_latex(a)); !s) return s.error();
  if (want("html") || want("plots")) {
    Result<std::vector<std::filesystem::path>> plots =
        a.paper_tables ? write_box_plots(a, dir) : Result<std::vector<std::filesystem::path>>(std::vector<std::filesystem::path>{});
    if (!plots) return plots.error();
    std::vector<std::string> svgs;
    for (const auto& p : *plots) {
      files.push_back(p);
      if (p.extension() == ".svg") {
        std::ifstream in(p);
        std::ostringstream ss;
        ss << in.rdbuf();
        svgs.push_back(ss.str());
      }
    }
    if (want("html"))
      if (Status s = put("report.html", report_html(a, svgs)); !s) return s.error();
  }
  if (want("psychds")) {
    Result<std::vector<std::filesystem::path>> p = write_psych_ds(db, a, dir / "psych-ds");
    if (!p) return p.error();
    files.insert(files.end(), p->begin(), p->end());
  }
  return files;
}

std::string participants_tsv(const Analysis& a) {
  // BIDS's participants.tsv: one row per participant, "n/a" where a field was not given.
  std::string s = "participant_id";
  for (const std::string& f : a.info_fields) s += "\t" + f;
  s += "\n";
  for (const auto& [who, fields] : a.info) {
    s += who;
    for (const std::string& f : a.info_fields) {
      auto it = fields.find(f);
      std::string v = it == fields.end() || it->second.empty() ? "n/a" : it->second;
      for (char& c : v)
        if (c == '\t' || c == '\n') c = ' ';
      s += "\t" + v;
    }
    s += "\n";
  }
  return s;
}

std::string participants_json(const Analysis& a) {
  nlohmann::json j = nlohmann::json::object();
  j["participant_id"] = {{"Description", "the participant's ID in the session database"}};
  for (const experiment::InfoField& f : a.protocol.participant_info) {
    nlohmann::json d = {{"Description", f.label}, {"Type", f.type}, {"Required", f.required}};
    if (!f.options.empty()) {
      nlohmann::json levels = nlohmann::json::object();
      for (const std::string& o : f.options) levels[o] = o;
      d["Levels"] = levels;
    }
    j[f.name] = d;
  }
  return j.dump(2) + "\n";
}

namespace {

// What each column of the Psych-DS data file is (schema.org PropertyValue).
nlohmann::json variable(const experiment::Protocol& p, const std::string& c) {
  static const std::map<std::string, std::string> known = {
      {"participant_id", "the participant's ID"},
      {"session", "the participant's session number (1, or more after a rerun)"},
      {"session_kind", "gui (on screen or with a physical sample), headless (from a responses file), simulated or imported"},
      {"session_status", "running, finished or aborted when exported"},
      {"latin_row", "the balanced Latin-square row that ordered the blocks (-1: imported)"},
      {"trial", "the trial's position in the session's schedule, from 0"},
      {"block", "the block, from 0, in presentation order"},
      {"repetition", "the repetition of the condition, from 0"},
      {"first", "paired comparison: the level shown first (left)"},
      {"second", "paired comparison: the level shown second (right)"},
      {"rating", "the rating on the protocol's scale"},
      {"value", "the numeric response: the rating, the slider's position, or for a paired comparison 1 when the second was chosen"},
      {"choice", "paired comparison: the chosen level"},
      {"rt_ms", "response time in milliseconds from the stimulus's onset"},
      {"shown_at", "the stimulus's onset, ISO 8601 UTC"},
      {"answered_at", "when the response was committed, ISO 8601 UTC"}};
  nlohmann::json v = {{"@type", "PropertyValue"}, {"name", c}};
  if (auto it = known.find(c); it != known.end()) v["description"] = it->second;
  if (const experiment::Factor* f = p.factor(c)) {
    std::string levels;
    for (const std::string& l : f->levels) levels += (levels.empty() ? "" : ", ") + l;
    v["description"] = "factor " + c + " (levels: " + levels + ")";
  }
  if (c.rfind("matched_", 0) == 0) v["description"] = "method of adjustment: the final " + c.substr(8) + " of the match";
  if (c == "rt_ms") v["unitText"] = "ms";
  if (c == "rating" && !p.scale.empty()) {
    v["minValue"] = p.min_rating();
    v["maxValue"] = p.max_rating();
  }
  return v;
}

}  // namespace

Result<std::vector<std::filesystem::path>> write_psych_ds(const std::filesystem::path& db, const Analysis& a,
                                                          const std::filesystem::path& dir) {
  Result<std::unique_ptr<experiment::StoreReader>> reader = experiment::StoreReader::open(db);
  if (!reader) return reader.error();
  Result<std::vector<std::vector<std::string>>> rows = (*reader)->response_rows(a.protocol);
  if (!rows) return rows.error();
  const std::vector<std::string> cols = experiment::StoreReader::response_columns(a.protocol);
  std::string csv;
  for (size_t i = 0; i < cols.size(); ++i) csv += std::string(i ? "," : "") + cols[i];
  csv += "\n";
  for (const std::vector<std::string>& row : *rows) {
    for (size_t i = 0; i < row.size(); ++i) csv += std::string(i ? "," : "") + csv_field(row[i]);
    csv += "\n";
  }
  nlohmann::json variables = nlohmann::json::array();
  for (const std::string& c : cols) variables.push_back(variable(a.protocol, c));
  std::string measure;
  switch (a.protocol.method) {
    case experiment::Method::Rating:
      measure = "Translucency ratings (scale " + std::to_string(a.protocol.min_rating()) + " = " +
                a.protocol.scale.front().label + " to " + std::to_string(a.protocol.max_rating()) + " = " +
                a.protocol.scale.back().label + ")";
      break;
    case experiment::Method::Slider: measure = "Translucency judgements on a continuous slider"; break;
    case experiment::Method::Paired: measure = "Paired comparisons of " + a.protocol.paired.factor; break;
    case experiment::Method::Matching: measure = "Method-of-adjustment matches of the shader's parameters"; break;
  }
  const nlohmann::json desc = {
      {"@context", "https://schema.org/"},
      {"@type", "Dataset"},
      {"name", a.protocol.name},
      {"description", measure + " collected with Lucent " + kVersion + ", protocol " + a.protocol.name + " " +
                          a.protocol.version + " (SHA-256 " + a.protocol.hash + ")."},
      {"variableMeasured", variables}};
  if (Status s = ensure_directory(dir / "data"); !s) return s.error();
  // Psych-DS keywords take letters and digits only: "printed-texture-study" -> "printedTextureStudy".
  const std::filesystem::path data = dir / "data" / ("study-" + experiment::psychds_value(a.protocol.name) + "_data.csv");
  if (Status s = write_text_file(dir / "dataset_description.json", desc.dump(2) + "\n"); !s) return s.error();
  if (Status s = write_text_file(data, csv); !s) return s.error();
  return std::vector<std::filesystem::path>{dir / "dataset_description.json", data};
}

}  // namespace lucent::analysis
