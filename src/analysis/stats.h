// Statistics for the rating tables: descriptive values, Student's t quantiles for confidence
// intervals, the Wilcoxon signed-rank test (exact for small samples without ties, normal
// approximation with tie and continuity corrections otherwise) and Holm's correction.
#pragma once

#include <cstddef>
#include <vector>

namespace lucent::analysis {

struct Describe {
  size_t n = 0;
  double mean = 0, sd = 0;      // sd with n - 1 (0 for n < 2)
  double ci_lo = 0, ci_hi = 0;  // 95 % t interval of the mean (the mean itself for n < 2)
};
Describe describe(const std::vector<double>& x);

// The regularized incomplete beta function I_x(a, b).
double incomplete_beta(double a, double b, double x);
// Student's t distribution: P(T <= t) with `df` degrees of freedom, and its inverse.
double t_cdf(double t, double df);
double t_quantile(double p, double df);
double normal_cdf(double z);

struct Wilcoxon {
  size_t n = 0;         // pairs with a non-zero difference
  double w_plus = 0;    // sum of the ranks of positive differences
  double z = 0;         // normal approximation (0 when exact)
  double p = 1;         // two-sided
  bool exact = false;
  double r = 0;             // effect size z / sqrt(n) (signed; from the exact p when exact)
  double rank_biserial = 0; // matched-pairs rank-biserial correlation (W+ - W-) / (W+ + W-)
};
// Paired: the differences x[i] - y[i]. Zero differences are dropped (Wilcoxon's method).
Wilcoxon wilcoxon_signed_rank(const std::vector<double>& x, const std::vector<double>& y);

// Holm-Bonferroni adjusted p values, in the input order.
std::vector<double> holm(const std::vector<double>& p);

}  // namespace lucent::analysis
