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

// The inverse of normal_cdf (bisection to 1e-12; p clamped to (1e-15, 1 - 1e-15)).
double normal_quantile(double p);

// The exact (Clopper-Pearson) interval of a binomial proportion k / n at `level` (0 to 1 for n = 0).
struct Interval {
  double lo = 0, hi = 1;
};
Interval clopper_pearson(size_t k, size_t n, double level = 0.95);

// Scale values from paired comparisons, wins[i][j] = how often i was chosen over j.
//   Thurstone Case V: S_i = mean over j of z(P_ij), P_ij = w_ij / (w_ij + w_ji) with P_ii = 1/2,
//     proportions of 0 or 1 clamped to 1/(2n) and 1 - 1/(2n) (Bock and Jones); pairs never
//     compared are left out of the mean. Units: the SD of a difference of discriminal processes.
//   Bradley-Terry: maximum-likelihood log worths (Hunter's MM iterations to 1e-12), mean 0. When
//     some stimulus never wins (or always does) the MLE is infinite: 0.5 is then added to every
//     compared pair's wins each way (`smoothed` says so).
// Both return one value per stimulus, mean 0.
std::vector<double> thurstone_case_v(const std::vector<std::vector<double>>& wins);
std::vector<double> bradley_terry(const std::vector<std::vector<double>>& wins, bool* smoothed = nullptr);

}  // namespace lucent::analysis
