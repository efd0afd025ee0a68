// The tables in print and for sharing: CSV (full precision, the mark as a column), Markdown
// (bold), LaTeX (\textcolor{red}), one self-contained HTML report (red text, the plots inline as
// SVG), and a Psych-DS dataset (dataset_description.json, data/*_data.csv).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "analysis/tables.h"
#include "core/result.h"

namespace lucent::analysis {

std::string format_value(double v, int decimals);

std::string tables_csv(const Table& t);  // row,column,value,marked,n,sd,ci_low,ci_high
std::string tests_csv(const Analysis& a);
std::string tables_markdown(const Analysis& a);
std::string tables_latex(const Analysis& a);
std::string report_html(const Analysis& a, const std::vector<std::string>& svg_plots);

// Writes the chosen formats ("csv", "md", "latex", "html", "all") into `dir`; returns the files.
Result<std::vector<std::filesystem::path>> write_report(const Analysis& a, const std::vector<std::string>& formats,
                                                        const std::filesystem::path& dir,
                                                        const std::filesystem::path& db);

// participants.tsv (BIDS style: participant_id and the form's fields, n/a where empty) and its
// participants.json describing each column.
std::string participants_tsv(const Analysis& a);
std::string participants_json(const Analysis& a);

// Psych-DS: <dir>/dataset_description.json and <dir>/data/study-<name>_data.csv (one row per response).
Result<std::vector<std::filesystem::path>> write_psych_ds(const std::filesystem::path& db, const Analysis& a,
                                                          const std::filesystem::path& dir);

}  // namespace lucent::analysis
