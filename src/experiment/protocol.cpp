#include "experiment/protocol.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <set>
#include <sstream>

#include "core/sha256.h"
#include "experiment/responses_csv.h"
#include "io/detail/toml_fields.h"

namespace lucent::experiment {

// ---- Condition ----

std::vector<std::pair<std::string, std::string>> Condition::all() const {
  if (!levels.empty()) return levels;
  return {{"geometry", geometry}, {"texture", texture}, {"lighting", lighting}, {"area", area}, {"view", view}};
}

std::string Condition::level(const std::string& factor) const {
  for (const auto& [f, l] : all())
    if (f == factor) return l;
  return "";
}

std::string Condition::key() const {
  std::string k;
  for (const auto& [f, l] : all()) k += (k.empty() ? "" : ";") + f + "=" + l;
  return k;
}

void Condition::set(const std::string& factor, const std::string& value) {
  if (levels.empty() && !(geometry.empty() && texture.empty() && lighting.empty() && area.empty() && view.empty()))
    levels = all();
  bool found = false;
  for (auto& [f, l] : levels)
    if (f == factor) l = value, found = true;
  if (!found) levels.push_back({factor, value});
  if (factor == "geometry") geometry = value;
  else if (factor == "texture") texture = value;
  else if (factor == "lighting") lighting = value;
  else if (factor == "area") area = value;
  else if (factor == "view") view = value;
}

Condition Condition::from_key(const std::string& key) {
  Condition c;
  size_t start = 0;
  while (start < key.size()) {
    size_t end = key.find(';', start);
    if (end == std::string::npos) end = key.size();
    const std::string item = key.substr(start, end - start);
    const size_t eq = item.find('=');
    if (eq != std::string::npos) c.set(item.substr(0, eq), item.substr(eq + 1));
    start = end + 1;
  }
  return c;
}

std::string Condition::describe() const {
  std::string s;
  for (const auto& [f, l] : all()) s += (s.empty() ? "" : " / ") + l;
  return s;
}

const char* method_name(Method m) {
  switch (m) {
    case Method::Rating: return "rating";
    case Method::Slider: return "slider";
    case Method::Paired: return "paired";
    case Method::Matching: return "matching";
  }
  return "?";
}

double DisplayProfile::pixels_for_degrees(double deg, int screen_width_px) const {
  const int px = width_px > 0 ? width_px : screen_width_px;
  const double size_cm = 2.0 * distance_cm * std::tan(0.5 * deg * 3.14159265358979323846 / 180.0);
  return size_cm / width_cm * double(px);
}

bool Protocol::valid_rating(int r) const {
  return std::any_of(scale.begin(), scale.end(), [r](const ScaleLevel& l) { return l.value == r; });
}

size_t Protocol::trials_per_participant() const {
  size_t n = 0;
  for (const ConditionGroup& g : parts) n += g.conditions.size() * size_t(g.repetitions);
  return n;
}

const Factor* Protocol::factor(const std::string& factor_name) const {
  for (const Factor& f : factors)
    if (f.name == factor_name) return &f;
  return nullptr;
}

bool Protocol::paper_design() const {
  if (method != Method::Rating || factors.size() != 5) return false;
  for (const char* f : {"geometry", "texture", "lighting", "area", "view"})
    if (!factor(f)) return false;
  return true;
}

namespace {

// The levels of `factor` that a list of conditions holds, in the factor's declared order.
std::vector<std::string> levels_in(const std::vector<Condition>& cs, const Factor* f) {
  std::vector<std::string> out;
  if (!f) return out;
  for (const std::string& l : f->levels)
    if (std::any_of(cs.begin(), cs.end(), [&](const Condition& c) { return c.level(f->name) == l; })) out.push_back(l);
  return out;
}

int square_rows(size_t n) { return n <= 1 ? 1 : n % 2 == 0 ? int(n) : int(2 * n); }

}  // namespace

int Protocol::latin_rows() const {
  if (!counterbalance || block_by.empty()) return 1;
  int rows = 1;
  for (const ConditionGroup& g : parts) rows = std::lcm(rows, square_rows(levels_in(g.conditions, factor(block_by)).size()));
  return rows;
}

namespace {

using toml_fields::Reader;

bool valid_name(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_')) return false;
  return true;
}

// A list of distinct, non-empty level names at node `n` (`key` names it).
Result<std::vector<std::string>> names_at(const Reader& r, const toml::node* n, const std::string& key) {
  const toml::array* a = n ? n->as_array() : nullptr;
  if (!a || a->empty()) return Error::bad_input(r.where(n, key) + ": expected a non-empty list of names");
  std::vector<std::string> out;
  for (const toml::node& e : *a) {
    std::optional<std::string> s = e.value<std::string>();
    if (!s || s->empty()) return Error::bad_input(r.where(&e, key) + ": expected non-empty strings");
    if (!valid_name(*s))
      return Error::bad_input(r.where(&e, key) + ": '" + *s + "': names are letters, digits, '-' and '_' (they name files and table rows)");
    if (std::find(out.begin(), out.end(), *s) != out.end())
      return Error::bad_input(r.where(&e, key) + ": '" + *s + "' is listed twice");
    out.push_back(*s);
  }
  return out;
}

// A table's entries in the order they were written (toml++ keeps them sorted by key).
std::vector<std::pair<std::string, const toml::node*>> in_file_order(const toml::table& t) {
  std::vector<std::pair<std::string, const toml::node*>> out;
  for (const auto& [k, v] : t) out.push_back({std::string(k.str()), &v});
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    const auto& sa = a.second->source().begin;
    const auto& sb = b.second->source().begin;
    return sa.line != sb.line ? sa.line < sb.line : sa.column < sb.column;
  });
  return out;
}

}  // namespace

#define LUCENT_TRY(var, expr)           \
  auto var##_r = (expr);                \
  if (!var##_r) return var##_r.error(); \
  auto var = std::move(var##_r).value()

Result<Protocol> parse_protocol(const std::string& text, const std::string& source, const std::filesystem::path& base_dir,
                                const std::optional<std::string>& conditions_csv) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    return Error::bad_input(source + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " +
                            std::string(e.description()));
  }
  const Reader r(source, root);
  for (auto [table, keys] : std::initializer_list<std::pair<const char*, std::set<std::string>>>{
           {"", {"study", "scale", "stimuli", "factors", "parts", "design", "response", "participant_info", "display"}},
           {"study", {"name", "version", "instructions"}},
           {"scale", {"values", "labels", "references", "definition"}},
           {"stimuli", {"geometries", "textures", "screen", "set"}},
           {"design", {"repetitions", "shuffle_within_block", "break_every", "block_by", "counterbalance", "conditions"}},
           {"response", {"method", "min", "max", "start", "step", "labels", "factor", "question", "layout", "parameters",
                         "target_factor", "targets", "stimulus"}},
           {"display", {"width_cm", "distance_cm", "width_px", "gamma", "lut", "stimulus_deg"}}}) {
    if (Status s = r.only_keys(table, keys); !s) return s.error();
  }

  Protocol p;
  p.text = text;
  LUCENT_TRY(name, r.string("study.name", ""));
  if (name.empty()) return Error::bad_input(source + ": study.name: missing");
  p.name = name;
  LUCENT_TRY(version, r.string("study.version", "1"));
  p.version = version;
  LUCENT_TRY(instructions, r.string("study.instructions", ""));
  p.instructions = instructions;
  LUCENT_TRY(definition, r.string("scale.definition", ""));
  p.definition = definition;
  LUCENT_TRY(method, r.choice("response.method", "rating", {"rating", "slider", "paired", "matching"}));
  p.method = method == "slider" ? Method::Slider : method == "paired" ? Method::Paired
             : method == "matching" ? Method::Matching : Method::Rating;

  // Scale (the rating method's): integer values, ascending; labels and references optional.
  if (const toml::node* values = r.node("scale.values"); values || p.method == Method::Rating) {
    if (!values || !values->as_array() || values->as_array()->size() < 2)
      return Error::bad_input(r.where(values, "scale.values") + ": expected a list of at least two whole numbers");
    for (const toml::node& e : *values->as_array()) {
      if (!e.is_integer()) return Error::bad_input(r.where(&e, "scale.values") + ": expected whole numbers");
      const int v = int(*e.value<int64_t>());
      if (!p.scale.empty() && v <= p.scale.back().value)
        return Error::bad_input(r.where(&e, "scale.values") + ": values must increase");
      p.scale.push_back({v, "", ""});
    }
  }
  if (const toml::node* labels = r.node("scale.labels")) {
    const toml::array* a = labels->as_array();
    if (!a || a->size() != p.scale.size())
      return Error::bad_input(r.where(labels, "scale.labels") + ": expected " + std::to_string(p.scale.size()) +
                              " labels, one per value");
    for (size_t i = 0; i < a->size(); ++i) {
      std::optional<std::string> s = (*a)[i].value<std::string>();
      if (!s) return Error::bad_input(r.where(&(*a)[i], "scale.labels") + ": expected strings");
      p.scale[i].label = *s;
    }
  }
  if (const toml::node* refs = r.node("scale.references")) {
    const toml::table* t = refs->as_table();
    if (!t) return Error::bad_input(r.where(refs, "scale.references") + ": expected a table of level = sample");
    for (const auto& [k, v] : *t) {
      const std::string key(k.str());
      char* end = nullptr;
      const long level = std::strtol(key.c_str(), &end, 10);
      auto it = std::find_if(p.scale.begin(), p.scale.end(), [&](const ScaleLevel& l) { return l.value == level; });
      if (key.empty() || *end != '\0' || it == p.scale.end())
        return Error::bad_input(r.where(&v, "scale.references." + key) + ": '" + key + "' is not a value of the scale");
      std::optional<std::string> s = v.value<std::string>();
      if (!s) return Error::bad_input(r.where(&v, "scale.references." + key) + ": expected the reference sample's name");
      it->reference = *s;
    }
  }

  // Factors: the stimuli's geometries and textures, then [factors] in the order written.
  auto add_factor = [&](const toml::node* at, const std::string& key, const std::string& fname,
                        std::vector<std::string> levels) -> Status {
    if (!valid_name(fname))
      return Error::bad_input(r.where(at, key) + ": '" + fname + "': factor names are letters, digits, '-' and '_'");
    if (p.factor(fname)) return Error::bad_input(r.where(at, key) + ": the factor '" + fname + "' is declared twice");
    p.factors.push_back({fname, std::move(levels)});
    return {};
  };
  if (const toml::node* g = r.node("stimuli.geometries")) {
    LUCENT_TRY(levels, names_at(r, g, "stimuli.geometries"));
    if (Status s = add_factor(g, "stimuli.geometries", "geometry", levels); !s) return s.error();
  }
  if (const toml::node* t = r.node("stimuli.textures")) {
    LUCENT_TRY(levels, names_at(r, t, "stimuli.textures"));
    if (Status s = add_factor(t, "stimuli.textures", "texture", levels); !s) return s.error();
  }
  if (const toml::node* f = r.node("factors")) {
    const toml::table* ft = f->as_table();
    if (!ft) return Error::bad_input(r.where(f, "factors") + ": expected NAME = [levels] entries or [factors.NAME] tables");
    for (const auto& [fname, node] : in_file_order(*ft)) {
      const std::string key = "factors." + fname;
      const toml::node* levels_node = node;
      if (const toml::table* t = node->as_table()) {
        const Reader fr(source, *t);
        if (Status s = fr.only_keys("", {"levels"}); !s) return Error::bad_input(r.where(node, key) + ": " + s.error().message);
        levels_node = t->get("levels");
        if (!levels_node) return Error::bad_input(r.where(node, key) + ".levels: missing (a list of names)");
      }
      LUCENT_TRY(levels, names_at(r, levels_node, key));
      if (Status s = add_factor(node, key, fname, levels); !s) return s.error();
    }
  }

  // A conditions file: one row per condition, a column per factor (PsychoPy's conditions file).
  std::vector<Condition> listed;  // its rows, when there is one
  if (const toml::node* cf = r.node("design.conditions")) {
    std::optional<std::string> f = cf->value<std::string>();
    if (!f || f->empty()) return Error::bad_input(r.where(cf, "design.conditions") + ": expected a CSV file name");
    const std::filesystem::path fp = std::filesystem::path(*f).is_absolute() ? std::filesystem::path(*f) : base_dir / *f;
    p.conditions_file = fp;
    std::string csv_text;
    if (conditions_csv) {
      csv_text = *conditions_csv;
    } else {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(fp, ec))
        return Error::bad_input(r.where(cf, "design.conditions") + ": " + fp.string() + " is not a file");
      if (std::filesystem::file_size(fp, ec) > (16u << 20))
        return Error::bad_input(r.where(cf, "design.conditions") + ": " + fp.string() + " is over 16 MiB (a conditions file lists conditions, not trials)");
      std::ifstream in(fp, std::ios::binary);
      if (!in) return Error::bad_input(r.where(cf, "design.conditions") + ": cannot open " + fp.string());
      std::ostringstream ss;
      ss << in.rdbuf();
      csv_text = ss.str();
    }
    p.conditions_csv = csv_text;
    const std::string csv_name = fp.string();
    LUCENT_TRY(table, parse_csv(csv_text, csv_name));
    const bool declared = !p.factors.empty();
    std::set<std::string> cols;
    for (const std::string& h : table.header) {
      if (!valid_name(h))
        return Error::bad_input(csv_name + ": line 1: column '" + h + "': names are letters, digits, '-' and '_'");
      if (!cols.insert(h).second) return Error::bad_input(csv_name + ": line 1: the column '" + h + "' appears twice");
      if (declared && !p.factor(h))
        return Error::bad_input(csv_name + ": line 1: the column '" + h + "' is not a factor of " + source +
                                " (its factors: " + [&] {
                                  std::string s;
                                  for (const Factor& fa : p.factors) s += (s.empty() ? "" : ", ") + fa.name;
                                  return s;
                                }() + ")");
    }
    if (declared) {
      for (const Factor& fa : p.factors)
        if (!cols.count(fa.name))
          return Error::bad_input(csv_name + ": line 1: no column for the factor '" + fa.name + "' declared in " + source);
    } else {
      for (const std::string& h : table.header) p.factors.push_back({h, {}});
    }
    std::set<std::string> seen_rows;
    for (size_t i = 0; i < table.rows.size(); ++i) {
      const auto& row = table.rows[i];
      const std::string at = csv_name + ": line " + std::to_string(table.lines[i]);
      if (row.size() != table.header.size())
        return Error::bad_input(at + ": " + std::to_string(row.size()) + " fields, the header has " +
                                std::to_string(table.header.size()));
      std::map<std::string, std::string> by;
      for (size_t c = 0; c < row.size(); ++c) by[table.header[c]] = row[c];
      Condition cond;
      for (Factor& fa : p.factors) {
        const std::string& v = by[fa.name];
        const bool known = std::find(fa.levels.begin(), fa.levels.end(), v) != fa.levels.end();
        if (declared && !known)
          return Error::bad_input(at + ": column '" + fa.name + "': '" + v + "' is not a level of the factor " + fa.name +
                                  " declared in " + source);
        if (!valid_name(v))
          return Error::bad_input(at + ": column '" + fa.name + "': '" + v + "': levels are letters, digits, '-' and '_'");
        if (!known) fa.levels.push_back(v);
        cond.set(fa.name, v);
      }
      if (!seen_rows.insert(cond.key()).second)
        return Error::bad_input(at + ": the condition " + cond.describe() + " is listed twice");
      listed.push_back(std::move(cond));
    }
    if (listed.empty()) return Error::bad_input(csv_name + ": no conditions (a header and at least one row)");
  }
  if (p.factors.empty())
    return Error::bad_input(source + ": factors: missing (declare [factors], [stimuli] geometries and textures, or a "
                            "design.conditions CSV)");
  auto levels_of = [&](const char* f) { return p.factor(f) ? p.factor(f)->levels : std::vector<std::string>{}; };
  p.geometries = levels_of("geometry");
  p.textures = levels_of("texture");
  p.lightings = levels_of("lighting");
  p.areas = levels_of("area");
  p.views = levels_of("view");

  // The response method's own settings.
  if (p.method == Method::Slider) {
    LUCENT_TRY(lo, r.number("response.min", 0, -1e9, 1e9));
    LUCENT_TRY(hi, r.number("response.max", 100, -1e9, 1e9));
    if (!(hi > lo)) return Error::bad_input(r.where(r.node("response.max"), "response.max") + ": must be above response.min");
    LUCENT_TRY(start, r.number("response.start", 0.5 * (lo + hi), lo, hi));
    LUCENT_TRY(step, r.number("response.step", (hi - lo) / 100.0, 1e-9, hi - lo));
    p.slider = {lo, hi, start, step, "", ""};
    if (const toml::node* l = r.node("response.labels")) {
      const toml::array* a = l->as_array();
      if (!a || a->size() != 2 || !(*a)[0].value<std::string>() || !(*a)[1].value<std::string>())
        return Error::bad_input(r.where(l, "response.labels") + ": expected two labels, for the minimum and the maximum");
      p.slider.min_label = *(*a)[0].value<std::string>();
      p.slider.max_label = *(*a)[1].value<std::string>();
    }
  }
  if (p.method == Method::Paired) {
    LUCENT_TRY(pf, r.string("response.factor", ""));
    const Factor* f = p.factor(pf);
    if (!f)
      return Error::bad_input(r.where(r.node("response.factor"), "response.factor") + ": '" + pf +
                              "' is not a factor (the paired method compares the levels of one factor)");
    if (f->levels.size() < 2)
      return Error::bad_input(r.where(r.node("response.factor"), "response.factor") + ": the factor '" + pf +
                              "' has one level; a comparison needs two");
    p.paired.factor = pf;
    LUCENT_TRY(q, r.string("response.question", p.paired.question));
    p.paired.question = q;
    LUCENT_TRY(layout, r.choice("response.layout", "side-by-side", {"side-by-side", "sequence"}));
    p.paired.sequential = layout == "sequence";
  }
  if (p.method == Method::Matching) {
    const toml::node* params = r.node("response.parameters");
    const toml::table* pt = params ? params->as_table() : nullptr;
    if (!pt || pt->empty())
      return Error::bad_input(r.where(params, "response.parameters") +
                              ": expected the adjusted parameters, e.g. rho_d = { min = 0, max = 1, start = 0.5, step = 0.05 }");
    for (const auto& [pname, node] : in_file_order(*pt)) {
      const std::string key = "response.parameters." + pname;
      if (pname != "rho_d" && pname != "rho_s" && pname != "alpha")
        return Error::bad_input(r.where(node, key) + ": '" + pname +
                                "' is not a shader parameter (rho_d, rho_s or alpha: the keys of lucent view)");
      const toml::table* t = node->as_table();
      if (!t) return Error::bad_input(r.where(node, key) + ": expected { min, max, start, step }");
      const Reader pr(source, *t);
      if (Status s = pr.only_keys("", {"min", "max", "start", "step"}); !s) return s.error();
      const double top = pname == "alpha" ? 1.0 : 1.0;
      LUCENT_TRY(lo, pr.number("min", pname == "alpha" ? 0.01 : 0.0, 0.0, top));
      LUCENT_TRY(hi, pr.number("max", top, 0.0, top));
      if (!(hi > lo)) return Error::bad_input(r.where(node, key) + ": max must be above min");
      LUCENT_TRY(start, pr.number("start", 0.5 * (lo + hi), lo, hi));
      LUCENT_TRY(step, pr.number("step", (hi - lo) / 20.0, 1e-6, hi - lo));
      p.matching.parameters.push_back({pname, lo, hi, start, step});
    }
    LUCENT_TRY(tf, r.string("response.target_factor", ""));
    const Factor* f = p.factor(tf);
    if (!f)
      return Error::bad_input(r.where(r.node("response.target_factor"), "response.target_factor") + ": '" + tf +
                              "' is not a factor (its levels name the targets to match)");
    p.matching.target_factor = tf;
    LUCENT_TRY(stim, r.string("response.stimulus", ""));
    if (!stim.empty()) p.matching.stimulus = std::filesystem::path(stim).is_absolute() ? std::filesystem::path(stim) : base_dir / stim;
    const toml::node* targets = r.node("response.targets");
    const toml::table* tt = targets ? targets->as_table() : nullptr;
    if (!tt) return Error::bad_input(r.where(targets, "response.targets") + ": expected a target per level of " + tf);
    for (const auto& [level, node] : in_file_order(*tt)) {
      const std::string key = "response.targets." + level;
      if (std::find(f->levels.begin(), f->levels.end(), level) == f->levels.end())
        return Error::bad_input(r.where(node, key) + ": '" + level + "' is not a level of factors." + tf);
      const toml::table* t = node->as_table();
      if (!t) return Error::bad_input(r.where(node, key) + ": expected { image = \"file.png\" } or { sample = \"name\" }");
      const Reader tr(source, *t);
      if (Status s = tr.only_keys("", {"image", "sample", "simulate"}); !s) return s.error();
      MatchTarget target;
      LUCENT_TRY(image, tr.string("image", ""));
      LUCENT_TRY(sample, tr.string("sample", ""));
      if (image.empty() == sample.empty())
        return Error::bad_input(r.where(node, key) + ": give either image (a target picture) or sample (a physical one)");
      if (!image.empty()) target.image = (std::filesystem::path(image).is_absolute() ? std::filesystem::path(image) : base_dir / image).string();
      target.sample = sample;
      if (const toml::node* sim = t->get("simulate")) {
        const toml::table* st = sim->as_table();
        if (!st) return Error::bad_input(r.where(sim, key + ".simulate") + ": expected parameter = value");
        for (const auto& [pn, pv] : *st) {
          const std::string pname(pn.str());
          auto it = std::find_if(p.matching.parameters.begin(), p.matching.parameters.end(),
                                 [&](const MatchParameter& m) { return m.name == pname; });
          std::optional<double> v = pv.value<double>();
          if (it == p.matching.parameters.end() || !v || *v < it->min || *v > it->max)
            return Error::bad_input(r.where(&pv, key + ".simulate." + pname) +
                                    ": expected one of the adjusted parameters, within its range");
          target.simulate[pname] = *v;
        }
      }
      p.matching.targets[level] = target;
    }
    for (const std::string& level : f->levels)
      if (!p.matching.targets.count(level))
        return Error::bad_input(r.where(targets, "response.targets") + ": the level '" + level + "' of " + tf + " has no target");
  }

  // Parts: each restricts any factors to some of their levels; the conditions are the crossed
  // levels (or the conditions file's rows) that pass.
  const toml::node* parts = r.node("parts");
  if (parts && (!parts->as_array() || parts->as_array()->empty()))
    return Error::bad_input(r.where(parts, "parts") + ": expected [[parts]] tables");
  LUCENT_TRY(reps, r.integer("design.repetitions", 1, 1, 100));
  p.repetitions = int(reps);
  std::set<std::string> seen;
  const size_t nparts = parts ? parts->as_array()->size() : 1;
  for (size_t i = 0; i < nparts; ++i) {
    const std::string key = "parts[" + std::to_string(i) + "]";
    std::map<std::string, std::vector<std::string>> only;
    ConditionGroup g;
    g.repetitions = p.repetitions;
    const toml::node* part = parts ? &(*parts->as_array())[i] : nullptr;
    if (part) {
      const toml::table* t = part->as_table();
      if (!t) return Error::bad_input(r.where(part, key) + ": expected a table");
      for (const auto& [k, v] : in_file_order(*t)) {
        if (k == "repetitions") {
          if (!v->is_integer() || *v->value<int64_t>() < 1 || *v->value<int64_t>() > 100)
            return Error::bad_input(r.where(v, key + ".repetitions") + ": expected a whole number from 1 to 100");
          g.repetitions = int(*v->value<int64_t>());
          continue;
        }
        const Factor* f = p.factor(k);
        if (!f) return Error::bad_input(r.where(v, key + "." + k) + ": '" + k + "' is not a factor of the protocol");
        std::vector<std::string> ls;
        if (std::optional<std::string> one = v->value<std::string>()) {
          ls = {*one};
        } else {
          LUCENT_TRY(many, names_at(r, v, key + "." + k));
          ls = many;
        }
        for (const std::string& l : ls)
          if (std::find(f->levels.begin(), f->levels.end(), l) == f->levels.end())
            return Error::bad_input(r.where(v, key + "." + k) + ": '" + l + "' is not a level of factors." + k);
        only[k] = ls;
      }
    }
    auto passes = [&](const Condition& c) {
      for (const auto& [f, ls] : only)
        if (std::find(ls.begin(), ls.end(), c.level(f)) == ls.end()) return false;
      return true;
    };
    std::vector<Condition> base;
    if (!listed.empty()) {
      for (const Condition& c : listed)
        if (passes(c)) base.push_back(c);
    } else {
      // The crossed levels, the last factor varying fastest.
      std::vector<size_t> at(p.factors.size(), 0);
      std::vector<std::vector<std::string>> use;
      for (const Factor& f : p.factors) use.push_back(only.count(f.name) ? only[f.name] : f.levels);
      size_t total = 1;
      for (const auto& u : use) {
        total *= u.size();
        if (total > kMaxTrials) return Error::bad_input(r.where(part, key) + ": more than " + std::to_string(kMaxTrials) + " conditions");
      }
      for (size_t n = 0; n < total; ++n) {
        Condition c;
        size_t rest = n;
        for (size_t fi = p.factors.size(); fi-- > 0;) {
          at[fi] = rest % use[fi].size();
          rest /= use[fi].size();
        }
        for (size_t fi = 0; fi < p.factors.size(); ++fi) c.set(p.factors[fi].name, use[fi][at[fi]]);
        base.push_back(std::move(c));
      }
    }
    if (p.method == Method::Paired) {
      // Every unordered pair of the compared factor's levels, the other factors as they were.
      const Factor& f = *p.factor(p.paired.factor);
      std::vector<std::string> groups;
      std::map<std::string, std::pair<Condition, std::vector<std::string>>> by;
      for (const Condition& c : base) {
        Condition rest = c;
        rest.set(f.name, "");
        const std::string k = rest.key();
        if (!by.count(k)) groups.push_back(k), by[k] = {rest, {}};
        by[k].second.push_back(c.level(f.name));
      }
      base.clear();
      for (const std::string& k : groups) {
        auto& [rest, ls] = by[k];
        std::vector<std::string> ordered;
        for (const std::string& l : f.levels)
          if (std::find(ls.begin(), ls.end(), l) != ls.end()) ordered.push_back(l);
        for (size_t a = 0; a < ordered.size(); ++a)
          for (size_t b = a + 1; b < ordered.size(); ++b) {
            Condition c = rest;
            c.set(f.name, ordered[a] + "|" + ordered[b]);
            base.push_back(c);
          }
      }
    }
    if (base.empty()) return Error::bad_input(r.where(part, key) + ": no condition of the protocol passes this part's levels");
    for (const Condition& c : base)
      if (!seen.insert(c.key()).second)
        return Error::bad_input(r.where(part, key) + ": the condition " + c.describe() + " is already in an earlier part");
    g.conditions = std::move(base);
    if (const Factor* v = p.factor("view"); v && !levels_in(g.conditions, v).empty()) g.view = levels_in(g.conditions, v)[0];
    g.lightings = levels_in(g.conditions, p.factor("lighting"));
    g.areas = levels_in(g.conditions, p.factor("area"));
    p.parts.push_back(std::move(g));
  }

  // Blocks and their order. Without design.block_by a protocol with a lighting factor is blocked
  // by it (booths are slow to re-light; the 2023 study's design).
  const toml::node* bb = r.node("design.block_by");
  LUCENT_TRY(block_by, r.string("design.block_by", p.factor("lighting") ? "lighting" : ""));
  if (block_by == "none") block_by.clear();
  if (!block_by.empty() && !p.factor(block_by))
    return Error::bad_input(r.where(bb, "design.block_by") + ": '" + block_by + "' is not a factor of the protocol");
  if (!block_by.empty() && p.method == Method::Paired && block_by == p.paired.factor)
    return Error::bad_input(r.where(bb, "design.block_by") + ": '" + block_by + "' is the compared factor; its levels are in every trial");
  p.block_by = block_by;
  LUCENT_TRY(cb, r.choice("design.counterbalance", "latin", {"latin", "none"}));
  p.counterbalance = cb == "latin";
  LUCENT_TRY(shuffle, r.boolean("design.shuffle_within_block", true));
  p.shuffle_within_block = shuffle;
  LUCENT_TRY(breaks, r.integer("design.break_every", 0, 0, 100000));
  p.break_every = int(breaks);

  // The participant form.
  if (const toml::node* info = r.node("participant_info")) {
    const toml::table* it = info->as_table();
    if (!it) return Error::bad_input(r.where(info, "participant_info") + ": expected NAME = { label, type, ... } entries");
    for (const auto& [fname, node] : in_file_order(*it)) {
      const std::string key = "participant_info." + fname;
      if (!valid_name(fname)) return Error::bad_input(r.where(node, key) + ": field names are letters, digits, '-' and '_'");
      InfoField field;
      field.name = fname;
      field.label = fname;
      field.where = r.where(node, key);
      if (std::optional<std::string> text_label = node->value<std::string>()) {
        field.label = *text_label;
      } else if (const toml::table* t = node->as_table()) {
        const Reader fr(source, *t);
        if (Status s = fr.only_keys("", {"label", "type", "options", "min", "max", "required"}); !s) return s.error();
        LUCENT_TRY(label, fr.string("label", fname));
        LUCENT_TRY(type, fr.choice("type", "text", {"text", "integer", "number", "choice"}));
        LUCENT_TRY(lo, fr.number("min", -1e300, -1e300, 1e300));
        LUCENT_TRY(hi, fr.number("max", 1e300, -1e300, 1e300));
        LUCENT_TRY(required, fr.boolean("required", true));
        field.label = label;
        field.type = type;
        field.min = lo;
        field.max = hi;
        field.required = required;
        if (type == "choice") {
          LUCENT_TRY(options, names_at(r, t->get("options"), key + ".options"));
          field.options = options;
        }
      } else {
        return Error::bad_input(r.where(node, key) + ": expected a label or { label, type, options, min, max, required }");
      }
      p.participant_info.push_back(std::move(field));
    }
  }

  // The display profile.
  if (const toml::node* d = r.node("display")) {
    p.display.set = true;
    p.display.source = r.where(d, "display");
    for (const char* k : {"width_cm", "distance_cm"}) {
      const toml::node* n = r.node(std::string("display.") + k);
      if (!n) return Error::bad_input(r.where(d, "display") + "." + k + ": missing (the profile needs the screen's width and the viewing distance in cm)");
      std::optional<double> v = n->value<double>();
      if (!v || !(*v > 0) || !std::isfinite(*v))
        return Error::bad_input(r.where(n, std::string("display.") + k) + ": must be a length above 0 cm");
      (std::string(k) == "width_cm" ? p.display.width_cm : p.display.distance_cm) = *v;
    }
    LUCENT_TRY(wpx, r.integer("display.width_px", 0, 0, 100000));
    p.display.width_px = int(wpx);
    LUCENT_TRY(gamma, r.number("display.gamma", 2.2, 0.1, 10));
    p.display.gamma = gamma;
    LUCENT_TRY(deg, r.number("display.stimulus_deg", 0, 0, 170));
    p.display.stimulus_deg = deg;
    if (const toml::node* lut = r.node("display.lut")) {
      LUCENT_TRY(values, r.numbers("display.lut", {}, 0, 0.0, 1.0));
      if (values.size() < 2) return Error::bad_input(r.where(lut, "display.lut") + ": expected at least two measured levels");
      for (size_t i = 1; i < values.size(); ++i)
        if (!(values[i] > values[i - 1]))
          return Error::bad_input(r.where(lut, "display.lut") + ": the measured luminances must rise with the input level");
      p.display.lut = values;
    }
  }

  if (const toml::node* screen = r.node("stimuli.screen")) {
    const toml::table* t = screen->as_table();
    if (!t) return Error::bad_input(r.where(screen, "stimuli.screen") + ": expected geometry.texture = \"file.toml\"");
    for (const auto& [g, row] : *t) {
      const std::string geo(g.str());
      if (std::find(p.geometries.begin(), p.geometries.end(), geo) == p.geometries.end())
        return Error::bad_input(r.where(&row, "stimuli.screen." + geo) + ": '" + geo + "' is not in stimuli.geometries");
      const toml::table* rt = row.as_table();
      if (!rt) return Error::bad_input(r.where(&row, "stimuli.screen." + geo) + ": expected texture = \"file.toml\"");
      for (const auto& [tx, file] : *rt) {
        const std::string tex(tx.str());
        const std::string key = "stimuli.screen." + geo + "." + tex;
        if (std::find(p.textures.begin(), p.textures.end(), tex) == p.textures.end())
          return Error::bad_input(r.where(&file, key) + ": '" + tex + "' is not in stimuli.textures");
        std::optional<std::string> f = file.value<std::string>();
        if (!f || f->empty()) return Error::bad_input(r.where(&file, key) + ": expected a stimulus file name");
        std::filesystem::path fp(*f);
        p.screen_files[geo + "/" + tex] = fp.is_absolute() ? fp : base_dir / fp;
      }
    }
  }
  if (const toml::node* set = r.node("stimuli.set")) {
    std::optional<std::string> f = set->value<std::string>();
    if (!f || f->empty()) return Error::bad_input(r.where(set, "stimuli.set") + ": expected the folder of a built stimulus set");
    const std::filesystem::path fp(*f);
    p.screen_set = fp.is_absolute() ? fp : base_dir / fp;
  }

  // A session is a person's hour or two: refused before any schedule is allocated when it would
  // exceed kMaxTrials (100,000 trials is some 55 hours at 2 s a trial).
  if (const size_t n = p.trials_per_participant(); n > kMaxTrials)
    return Error::bad_input(source + ": " + std::to_string(n) + " trials per participant (conditions x repetitions); a "
                            "session holds at most " + std::to_string(kMaxTrials));
  // The hash names what ran: the file's text, and the conditions file's when there is one.
  p.hash = p.conditions_csv.empty() ? sha256_hex(text) : sha256_hex(text + "\n" + p.conditions_csv);
  return p;
}

Result<Protocol> load_protocol(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error::bad_input(path.string() + ": cannot open the protocol");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_protocol(s.str(), path.string(), path.parent_path());
}

Result<std::map<std::string, std::string>> check_participant_info(const Protocol& p,
                                                                  const std::map<std::string, std::string>& given) {
  std::map<std::string, std::string> out;
  for (const auto& [k, v] : given)
    if (std::none_of(p.participant_info.begin(), p.participant_info.end(), [&](const InfoField& f) { return f.name == k; }))
      return Error::bad_input("--info: '" + k + "' is not a participant_info field of " + p.name).with_setting("info");
  for (const InfoField& f : p.participant_info) {
    auto it = given.find(f.name);
    const std::string v = it == given.end() ? "" : it->second;
    const std::string at = (f.where.empty() ? p.name + ": participant_info." + f.name : f.where) + " (" + f.label + ")";
    if (v.empty()) {
      if (f.required) return Error::bad_input(at + ": required, and left empty").with_setting("info");
      out[f.name] = "";
      continue;
    }
    if (f.type == "integer" || f.type == "number") {
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (*end != '\0' || !std::isfinite(x) || (f.type == "integer" && x != std::floor(x)))
        return Error::bad_input(at + ": '" + v + "' is not " + (f.type == "integer" ? "a whole number" : "a number")).with_setting("info");
      if (x < f.min || x > f.max) {
        char range[96];
        std::snprintf(range, sizeof range, " is outside %g to %g", f.min, f.max);
        return Error::bad_input(at + ": " + v + range).with_setting("info");
      }
    } else if (f.type == "choice") {
      if (std::find(f.options.begin(), f.options.end(), v) == f.options.end()) {
        std::string opts;
        for (const std::string& o : f.options) opts += (opts.empty() ? "" : ", ") + o;
        return Error::bad_input(at + ": '" + v + "' is not one of " + opts).with_setting("info");
      }
    }
    out[f.name] = v;
  }
  return out;
}

std::filesystem::path screen_set_image(const Protocol& p, const std::string& geometry, const std::string& texture,
                                       const std::string& lighting, const std::string& area) {
  return *p.screen_set / geometry / "renders" / (texture + "_" + lighting + "_" + area + ".png");
}

Status check_screen_set(const Protocol& p) {
  if (!p.screen_set) return Error::bad_input(p.name + ": the protocol names no stimuli.set");
  std::error_code ec;
  size_t missing = 0;
  std::string first;
  for (const ConditionGroup& g : p.parts)
    for (const Condition& c : g.conditions) {
      std::vector<std::string> textures = {c.texture};
      if (p.method == Method::Paired && p.paired.factor == "texture") {
        const size_t bar = c.texture.find('|');
        textures = {c.texture.substr(0, bar), c.texture.substr(bar + 1)};
      }
      for (const std::string& tex : textures) {
        const std::filesystem::path f = screen_set_image(p, c.geometry, tex, c.lighting, c.area);
        if (!std::filesystem::is_regular_file(f, ec))
          if (missing++ == 0) first = f.string();
      }
    }
  if (missing)
    return Error::bad_input(p.screen_set->string() + ": the stimulus set lacks " + std::to_string(missing) +
                            " render(s) the protocol's trials need, first " + first +
                            " (build it with lucent stimuli build)");
  return {};
}

}  // namespace lucent::experiment
