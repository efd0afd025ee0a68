#include "io/detail/toml_fields.h"

#include <cmath>
#include <sstream>

namespace lucent::toml_fields {

namespace {
std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

Result<toml::table> parse_file(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    return Error::bad_input(path + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " +
                            std::string(e.description()));
  }
}

std::string Reader::where(const toml::node* node, const std::string& key) const {
  if (node && node->source().begin.line > 0)
    return file_ + ":" + std::to_string(node->source().begin.line) + ": " + key;
  return file_ + ": " + key;
}

Result<double> Reader::number(const std::string& key, double fallback, double lo, double hi) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  std::optional<double> v = n->value<double>();  // integers convert too
  if (!v || !(n->is_floating_point() || n->is_integer())) return Error::bad_input(where(n, key) + ": expected a number");
  if (!std::isfinite(*v) || *v < lo || *v > hi)
    return Error::bad_input(where(n, key) + ": " + num(*v) + " is out of range (" + num(lo) + " to " + num(hi) + ")");
  return *v;
}

Result<long> Reader::integer(const std::string& key, long fallback, long lo, long hi) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  if (!n->is_integer()) return Error::bad_input(where(n, key) + ": expected a whole number");
  const long v = long(*n->value<int64_t>());
  if (v < lo || v > hi)
    return Error::bad_input(where(n, key) + ": " + std::to_string(v) + " is out of range (" + std::to_string(lo) +
                            " to " + std::to_string(hi) + ")");
  return v;
}

Result<bool> Reader::boolean(const std::string& key, bool fallback) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  if (!n->is_boolean()) return Error::bad_input(where(n, key) + ": expected true or false");
  return *n->value<bool>();
}

Result<std::string> Reader::string(const std::string& key, const std::string& fallback) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  if (!n->is_string()) return Error::bad_input(where(n, key) + ": expected a string");
  return *n->value<std::string>();
}

Result<std::string> Reader::choice(const std::string& key, const std::string& fallback,
                                   const std::vector<std::string>& allowed) const {
  Result<std::string> s = string(key, fallback);
  if (!s) return s;
  for (const std::string& a : allowed)
    if (*s == a) return s;
  std::string list;
  for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
  return Error::bad_input(where(node(key), key) + ": '" + *s + "' is not one of " + list);
}

Result<std::vector<double>> Reader::numbers(const std::string& key, std::vector<double> fallback, size_t count,
                                            double lo, double hi) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  const toml::array* arr = n->as_array();
  if (!arr || (count > 0 && arr->size() != count) || (count == 0 && arr->empty()))
    return Error::bad_input(where(n, key) + ": expected an array of " +
                            (count > 0 ? std::to_string(count) : std::string("one or more")) + " numbers");
  std::vector<double> out;
  for (const toml::node& e : *arr) {
    std::optional<double> v = e.value<double>();
    if (!v || !(e.is_floating_point() || e.is_integer())) return Error::bad_input(where(&e, key) + ": expected numbers");
    if (!std::isfinite(*v) || *v < lo || *v > hi)
      return Error::bad_input(where(&e, key) + ": " + num(*v) + " is out of range (" + num(lo) + " to " + num(hi) + ")");
    out.push_back(*v);
  }
  return out;
}

Status Reader::only_keys(const std::string& table, const std::set<std::string>& known) const {
  const toml::node* n = table.empty() ? &root_ : node(table);
  if (!n) return {};
  const toml::table* t = n->as_table();
  if (!t) return Error::bad_input(where(n, table) + ": expected a table");
  for (const auto& [k, v] : *t) {
    const std::string key(k.str());
    if (!known.count(key)) {
      std::string list;
      for (const std::string& s : known) list += (list.empty() ? "" : ", ") + s;
      return Error::bad_input(where(&v, table.empty() ? key : table + "." + key) + ": unknown key (known: " + list + ")");
    }
  }
  return {};
}

}  // namespace lucent::toml_fields
