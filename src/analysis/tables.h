// Tables 1-4 of "Perceptual Translucency in 3D Printing Using Surface Texture" (section 4.3)
// from a session database: SQL sums the ratings per session and condition over a covering index
// (a million responses in well under a second); the participants' cell means and the tables
// follow from those sums. With what a reviewer asks for next: n, SD and 95 %
// intervals per cell, Wilcoxon signed-rank tests of each texture against none with Holm's
// correction, the rating distributions behind the box plots, and the incomplete data.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "analysis/stats.h"
#include "core/result.h"
#include "experiment/protocol.h"

namespace lucent::analysis {

struct Cell {
  std::optional<double> value;  // empty: no data
  bool marked = false;          // the paper's red
  Describe stats;               // over participants' means (Table 1)
};

struct Table {
  std::string id, title, note;
  std::vector<std::string> rows, columns;
  std::vector<std::vector<Cell>> cells;  // [row][column]
  int decimals = 2;                      // in print; CSV has full precision
  bool intervals = false;                // print each cell's 95 % interval beside it
};

struct TestRow {
  std::string geometry, texture, lighting, area, view;
  Wilcoxon w;
  size_t pairs = 0;      // participants with both cells
  double p_holm = 1;
};

struct Analysis {
  experiment::Protocol protocol;
  bool paper_tables = false;  // Tables 1-4 of the 2023 paper (its design, preset paper2023)
  Table table1, table2, table3, table4;
  // Any protocol: means by a factor or a pair of factors (rating and slider), the paired
  // comparison's proportions and scale values, the matching's mean parameters per condition.
  std::vector<Table> design_tables;
  // Counterbalancing: the live participants per Latin-square row, and whether that is balanced.
  std::string balance;
  bool balanced = true;
  // The participant form's fields (participants.tsv): the protocol's field names, and per participant.
  std::vector<std::string> info_fields;
  std::map<std::string, std::map<std::string, std::string>> info;
  std::vector<TestRow> tests;
  // Ratings (participants' cell means) per sample "geometry/texture" and condition "lighting/area/view".
  std::map<std::string, std::map<std::string, std::vector<double>>> distributions;
  std::vector<std::string> incomplete_cells;        // cells with fewer participants than the most
  std::vector<std::string> unfinished_participants;  // "p07 (session 1: running, 57 of 120)"
  size_t participants = 0, responses = 0;
  bool complete_only = false;
};

struct AnalysisOptions {
  std::optional<std::filesystem::path> protocol;  // default: the one protocol in the database
  bool complete_only = false;                      // only finished sessions
  // Means by these factors, one or two each ("lighting", "geometry,texture"); empty: by each
  // factor alone, unless the paper's preset gives its tables.
  std::vector<std::vector<std::string>> by;
  std::string preset = "auto";  // auto (paper2023 for the paper's design), paper2023, none
};

Result<Analysis> analyze(const std::filesystem::path& db, const AnalysisOptions& options = {});

// An empty table of rows x columns.
Table make_table(std::string id, std::string title, std::vector<std::string> rows, std::vector<std::string> cols);

// Marks the largest value of each row where the row has more than one value; values equal at the
// table's printed precision are ties and are all marked.
void mark_row_max(Table& t);

}  // namespace lucent::analysis
