// The analysis of any protocol, beside the 2023 paper's tables: means by any factor or pair of
// factors (rating scale, slider), a paired comparison's proportions (exact binomial intervals),
// position bias and Thurstone Case V / Bradley-Terry scale values, a matching's mean parameters
// per condition with t intervals; the Latin-square balance of the live participants, the
// participant form's fields and the cells with fewer participants than the fullest.
#pragma once

#include <unordered_map>

#include "analysis/tables.h"
#include "experiment/store.h"

namespace lucent::analysis {

// Fills an.design_tables, balance, info (and participants, responses, incomplete cells where
// the paper's tables did not). `session_person`: the analysed sessions -> index into `people`.
Status design_tables(const experiment::StoreReader& db, Analysis& an, const AnalysisOptions& options,
                     const std::unordered_map<int64_t, size_t>& session_person, const std::vector<std::string>& people);

}  // namespace lucent::analysis
