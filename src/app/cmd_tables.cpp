#include <algorithm>
#include <iostream>
#include <sstream>

#include "analysis/report.h"
#include "app/cli.h"

namespace lucent::cli {

int run_tables(const Args& args) {
  auto db = args.value("db");
  if (!db) return report(Error::bad_input("--db DB is required"));
  analysis::AnalysisOptions opts;
  if (auto p = args.value("protocol")) opts.protocol = *p;
  opts.complete_only = args.flag("complete-only");
  opts.preset = args.text("preset");
  if (opts.preset != "auto" && opts.preset != "paper2023" && opts.preset != "none")
    return report(Error::bad_input("--preset: '" + opts.preset + "' is not auto, paper2023 or none").with_setting("preset"));
  if (auto by = args.value("by")) {
    std::stringstream groups(*by);
    for (std::string g; std::getline(groups, g, ';');) {
      std::vector<std::string> factors;
      std::stringstream fs(g);
      for (std::string f; std::getline(fs, f, ',');)
        if (!f.empty()) factors.push_back(f);
      opts.by.push_back(factors);
    }
  }
  std::vector<std::string> formats;
  std::stringstream ss(args.text("format"));
  for (std::string f; std::getline(ss, f, ',');) {
    if (f != "csv" && f != "md" && f != "latex" && f != "html" && f != "plots" && f != "psychds" && f != "all")
      return report(Error::bad_input("--format: '" + f + "' is not csv, md, latex, html, plots, psychds or all"));
    formats.push_back(f);
  }
  if (std::find(formats.begin(), formats.end(), "all") != formats.end()) formats.push_back("psychds");
  Result<analysis::Analysis> a = analysis::analyze(*db, opts);
  if (!a) return report(a.error());
  const std::filesystem::path out = args.text("out");
  Result<std::vector<std::filesystem::path>> files = analysis::write_report(*a, formats, out, *db);
  if (!files) return report(files.error());
  std::cout << a->protocol.name << ": " << a->participants << " participants, " << a->responses << " responses\n";
  if (!a->balance.empty()) std::cout << "counterbalancing: " << a->balance << "\n";
  if (!a->incomplete_cells.empty() || !a->unfinished_participants.empty())
    std::cout << "incomplete data: " << a->incomplete_cells.size() << " cells with fewer participants, "
              << a->unfinished_participants.size() << " unfinished sessions (listed in the report)\n";
  for (const auto& f : *files) std::cout << "wrote " << f.string() << "\n";
  if (std::find(formats.begin(), formats.end(), "md") != formats.end() ||
      std::find(formats.begin(), formats.end(), "all") != formats.end()) {
    // The four tables on the terminal too, as in tables.md.
    const std::string md = analysis::tables_markdown(*a);
    std::cout << "\n" << md.substr(0, std::min(md.find("## Table 1 per cell"), md.find("## Incomplete data")));
  }
  return kOk;
}

}  // namespace lucent::cli
