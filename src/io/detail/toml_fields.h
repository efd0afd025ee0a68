// Internal to src/ .cpp files: typed, validated reads of TOML fields with messages that name the
// file, line and key ("set.toml:12: material.rho_d: 1.5 is out of range (0 to 1)"). toml++
// types never reach a public header.
#pragma once

#include <optional>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "core/result.h"

namespace lucent::toml_fields {

// Parses a file; a syntax error names its line and column.
Result<toml::table> parse_file(const std::string& path);

class Reader {
 public:
  Reader(std::string file, const toml::table& root) : file_(std::move(file)), root_(root) {}

  // "file:line: key: what" for the node (or the file when the node has no position).
  std::string where(const toml::node* node, const std::string& key) const;
  const std::string& file() const { return file_; }

  // Values at a dotted key ("material.rho_d"); absent keys give the fallback, wrong types and
  // out-of-range values give an Error.
  Result<double> number(const std::string& key, double fallback, double lo, double hi) const;
  Result<long> integer(const std::string& key, long fallback, long lo, long hi) const;
  Result<bool> boolean(const std::string& key, bool fallback) const;
  Result<std::string> string(const std::string& key, const std::string& fallback) const;
  Result<std::string> choice(const std::string& key, const std::string& fallback,
                             const std::vector<std::string>& allowed) const;
  // `count` numbers, or any non-empty list for count 0.
  Result<std::vector<double>> numbers(const std::string& key, std::vector<double> fallback, size_t count, double lo,
                                      double hi) const;

  // Refuses keys a table does not know: typos must not pass silently.
  Status only_keys(const std::string& table, const std::set<std::string>& known) const;
  const toml::node* node(const std::string& key) const { return root_.at_path(key).node(); }

 private:
  std::string file_;
  const toml::table& root_;
};

}  // namespace lucent::toml_fields
