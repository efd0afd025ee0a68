// Box plots of the rating distributions, like Figure 12 of the 2023 paper: one figure per
// geometry, boxes per condition and texture. Drawn with PLplot (PNG through its cairo driver,
// SVG through its svg driver).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "analysis/tables.h"
#include "core/result.h"

namespace lucent::analysis {

struct BoxStats {
  double min = 0, q1 = 0, median = 0, q3 = 0, max = 0;  // whiskers: the data within 1.5 IQR
  std::vector<double> outliers;
  size_t n = 0;
};
BoxStats box_stats(std::vector<double> values);

// Writes boxplot_<geometry>.png and .svg into `dir`; returns the files written.
Result<std::vector<std::filesystem::path>> write_box_plots(const Analysis& analysis, const std::filesystem::path& dir);

}  // namespace lucent::analysis
