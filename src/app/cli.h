// The `lucent` command line: subcommands, their options and help, and the exit-code convention
// (0 success, 1 runtime failure, 2 bad usage or bad input).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/repair.h"
#include "core/result.h"

namespace lucent::cli {

inline constexpr int kOk = 0;
inline constexpr int kRuntimeFailure = 1;
inline constexpr int kBadUsage = 2;

struct Option {
  std::string name;         // without the leading "--"
  std::string value_name;   // empty: a flag without a value
  std::string help;
  std::string default_value;
};

class Args {
 public:
  std::vector<std::string> positional;
  bool flag(const std::string& name) const { return flags_.count(name) > 0; }
  std::optional<std::string> value(const std::string& name) const;
  std::string value_or(const std::string& name, const std::string& fallback) const;
  // Integer and number options, checked against a range; bad values are usage errors.
  Result<long> integer(const std::string& name, long fallback, long lo, long hi) const;
  Result<double> number(const std::string& name, double fallback, double lo, double hi) const;
  // The same with the default the help prints: the command's option table holds it once. An option
  // the table gives no default (or one that does not parse) is a bug, not bad input.
  std::string text(const std::string& name) const;
  const std::string& default_of(const std::string& name) const;
  Result<long> integer(const std::string& name, long lo, long hi) const;
  Result<double> number(const std::string& name, double lo, double hi) const;

  std::map<std::string, std::string> values_;
  std::map<std::string, bool> flags_;
  const std::vector<Option>* options_ = nullptr;  // the command's table (set by main)
};

struct Command {
  std::string name;
  std::string summary;     // one line for the overview
  std::string usage;       // "lucent info MESH [--json FILE]"
  std::string description; // a paragraph for --help
  std::vector<Option> options;
  size_t min_positional = 0, max_positional = 0;
  int (*run)(const Args&) = nullptr;
};

const std::vector<Command>& commands();
const Command& command(const std::string& name);  // one of commands(); a name not there is a bug

// `lucent bench`'s defaults where its benchmarks differ (its help prints these).
struct BenchDefaults {
  static constexpr int render_frames = 15, translucency_frames = 10;
  static constexpr int textures_reference_spp = 512, translucency_reference_spp = 256;
  static constexpr const char* app_out = "results/bench-app";
  static constexpr const char* translucency_out = "results/bench-translucency";
  static constexpr const char* translucency_lightings = "front,back,top,diffused";
};
int main(int argc, char** argv);

// Prints an Error and returns its exit code.
int report(const Error& error);

// The commands, each in its own file.
int run_demo(const Args&);
int run_bake(const Args&);
int run_info(const Args&);
int run_repair(const Args&);
// The repair's options from --max-hole, --weld-tolerance and --keep-pinches (cmd_repair.cpp).
Result<RepairOptions> repair_options(const Args& args);
// Thickens the walls thinner than --min-wall-mm at --size-mm (cmd_repair.cpp); what it did, as text.
Result<std::string> thicken_for_print(const Args& args, Mesh& mesh);
int run_render(const Args&);
int run_compare(const Args&);
int run_view(const Args&);
int run_bench(const Args&);
int run_session(const Args&);
int run_import(const Args&);
int run_tables(const Args&);
int run_textures(const Args&);
int run_export(const Args&);
int run_calibrate_print(const Args&);
int run_stimuli(const Args&);
int run_app(const Args&);
int run_reference(const Args&);
int run_fit(const Args&);
int bench_translucency(const Args&);
int bench_vertex(const Args&);

}  // namespace lucent::cli
