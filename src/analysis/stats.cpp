#include "analysis/stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace lucent::analysis {

Describe describe(const std::vector<double>& x) {
  Describe d;
  d.n = x.size();
  if (x.empty()) return d;
  d.mean = std::accumulate(x.begin(), x.end(), 0.0) / double(d.n);
  if (d.n < 2) {
    d.ci_lo = d.ci_hi = d.mean;
    return d;
  }
  double ss = 0;
  for (double v : x) ss += (v - d.mean) * (v - d.mean);
  d.sd = std::sqrt(ss / double(d.n - 1));
  const double half = t_quantile(0.975, double(d.n - 1)) * d.sd / std::sqrt(double(d.n));
  d.ci_lo = d.mean - half;
  d.ci_hi = d.mean + half;
  return d;
}

namespace {
// Continued fraction of the incomplete beta (modified Lentz).
double beta_cf(double a, double b, double x) {
  const double tiny = 1e-300;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::abs(d) < tiny) d = tiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 300; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((a + m2 - 1) * (a + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1));
    d = 1.0 + aa * d;
    if (std::abs(d) < tiny) d = tiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-15) break;
  }
  return h;
}
}  // namespace

double incomplete_beta(double a, double b, double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  const double lbeta = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b);
  const double front = std::exp(lbeta + a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1) / (a + b + 2)) return front * beta_cf(a, b, x) / a;
  return 1.0 - front * beta_cf(b, a, 1 - x) / b;
}

double t_cdf(double t, double df) {
  const double x = df / (df + t * t);
  const double tail = 0.5 * incomplete_beta(df / 2, 0.5, x);
  return t >= 0 ? 1 - tail : tail;
}

double t_quantile(double p, double df) {
  double lo = -1e3, hi = 1e3;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (t_cdf(mid, df) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

Wilcoxon wilcoxon_signed_rank(const std::vector<double>& x, const std::vector<double>& y) {
  Wilcoxon w;
  std::vector<double> d;
  for (size_t i = 0; i < std::min(x.size(), y.size()); ++i)
    if (x[i] - y[i] != 0.0) d.push_back(x[i] - y[i]);
  w.n = d.size();
  if (w.n == 0) return w;
  std::vector<size_t> order(w.n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return std::abs(d[a]) < std::abs(d[b]); });
  std::vector<double> rank(w.n);
  double tie_term = 0;  // sum of t^3 - t over tie groups
  bool ties = false;
  for (size_t i = 0; i < w.n;) {
    size_t j = i;
    while (j + 1 < w.n && std::abs(d[order[j + 1]]) == std::abs(d[order[i]])) ++j;
    const double avg = 0.5 * double(i + j) + 1.0;
    for (size_t k = i; k <= j; ++k) rank[order[k]] = avg;
    const double t = double(j - i + 1);
    if (t > 1) ties = true;
    tie_term += t * t * t - t;
    i = j + 1;
  }
  double w_minus = 0;
  for (size_t i = 0; i < w.n; ++i) (d[i] > 0 ? w.w_plus : w_minus) += rank[i];
  const double total = w.w_plus + w_minus;
  w.rank_biserial = total > 0 ? (w.w_plus - w_minus) / total : 0;
  const double n = double(w.n);
  const double mean = n * (n + 1) / 4;
  if (w.n <= 25 && !ties) {
    // Exact: count the subsets of ranks 1..n by their sum.
    const int max_sum = int(w.n * (w.n + 1) / 2);
    std::vector<double> ways(size_t(max_sum) + 1, 0.0);
    ways[0] = 1;
    for (int r = 1; r <= int(w.n); ++r)
      for (int s = max_sum; s >= r; --s) ways[size_t(s)] += ways[size_t(s - r)];
    const double all = std::ldexp(1.0, int(w.n));
    const int wp = int(std::lround(w.w_plus));
    const int lo_tail = std::min(wp, max_sum - wp);
    double cum = 0;
    for (int s = 0; s <= lo_tail; ++s) cum += ways[size_t(s)];
    w.p = std::min(1.0, 2 * cum / all);
    w.exact = true;
    // The z that gives the same two-sided p, signed like W+ - mean: an effect size comparable
    // with the approximate case.
    double lo = 0, hi = 40;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (2 * (1 - normal_cdf(mid)) > w.p ? lo : hi) = mid;
    }
    w.z = (w.w_plus >= mean ? 1 : -1) * 0.5 * (lo + hi);
  } else {
    const double var = n * (n + 1) * (2 * n + 1) / 24 - tie_term / 48;
    const double diff = w.w_plus - mean;
    const double cc = diff > 0 ? -0.5 : (diff < 0 ? 0.5 : 0.0);  // continuity correction
    w.z = var > 0 ? (diff + cc) / std::sqrt(var) : 0;
    w.p = std::min(1.0, 2 * (1 - normal_cdf(std::abs(w.z))));
  }
  w.r = w.z / std::sqrt(n);
  return w;
}

std::vector<double> holm(const std::vector<double>& p) {
  const size_t m = p.size();
  std::vector<size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  std::vector<double> adj(m);
  double running = 0;
  for (size_t k = 0; k < m; ++k) {
    running = std::max(running, std::min(1.0, double(m - k) * p[order[k]]));
    adj[order[k]] = running;
  }
  return adj;
}

double normal_quantile(double p) {
  p = std::clamp(p, 1e-15, 1.0 - 1e-15);
  double lo = -40, hi = 40;
  for (int i = 0; i < 200 && hi - lo > 1e-12; ++i) {
    const double mid = 0.5 * (lo + hi);
    (normal_cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

namespace {
// The x with I_x(a, b) = q (bisection; I rises with x).
double beta_quantile(double a, double b, double q) {
  double lo = 0, hi = 1;
  for (int i = 0; i < 200 && hi - lo > 1e-14; ++i) {
    const double mid = 0.5 * (lo + hi);
    (incomplete_beta(a, b, mid) < q ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

Interval clopper_pearson(size_t k, size_t n, double level) {
  Interval iv;
  if (n == 0) return iv;
  const double alpha = 1.0 - level;
  iv.lo = k == 0 ? 0.0 : beta_quantile(double(k), double(n - k + 1), alpha / 2);
  iv.hi = k == n ? 1.0 : beta_quantile(double(k + 1), double(n - k), 1.0 - alpha / 2);
  return iv;
}

std::vector<double> thurstone_case_v(const std::vector<std::vector<double>>& w) {
  const size_t n = w.size();
  std::vector<double> s(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    double sum = 0;  // the diagonal's z(1/2) = 0 counts in the mean
    int count = 1;
    for (size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double total = w[i][j] + w[j][i];
      if (total <= 0) continue;
      const double p = std::clamp(w[i][j] / total, 0.5 / total, 1.0 - 0.5 / total);
      sum += normal_quantile(p);
      ++count;
    }
    s[i] = sum / count;
  }
  const double mean = n ? std::accumulate(s.begin(), s.end(), 0.0) / double(n) : 0.0;
  for (double& v : s) v -= mean;
  return s;
}

std::vector<double> bradley_terry(const std::vector<std::vector<double>>& w0, bool* smoothed) {
  const size_t n = w0.size();
  std::vector<std::vector<double>> w = w0;
  bool smooth = false;
  for (size_t i = 0; i < n; ++i) {
    double won = 0, lost = 0;
    for (size_t j = 0; j < n; ++j)
      if (j != i) won += w[i][j], lost += w[j][i];
    if (won <= 0 || lost <= 0) smooth = true;
  }
  if (smooth)
    for (size_t i = 0; i < n; ++i)
      for (size_t j = 0; j < n; ++j)
        if (i != j && w0[i][j] + w0[j][i] > 0) w[i][j] += 0.5;
  if (smoothed) *smoothed = smooth;
  std::vector<double> pi(n, 1.0);
  for (int it = 0; it < 100000; ++it) {
    double change = 0;
    std::vector<double> next(n, 1.0);
    for (size_t i = 0; i < n; ++i) {
      double won = 0, denom = 0;
      for (size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        const double nij = w[i][j] + w[j][i];
        won += w[i][j];
        if (nij > 0) denom += nij / (pi[i] + pi[j]);
      }
      next[i] = denom > 0 ? won / denom : pi[i];
    }
    // Geometric mean 1 (log worths of mean 0).
    double lg = 0;
    for (double v : next) lg += std::log(std::max(v, 1e-300));
    const double g = std::exp(lg / double(n));
    for (size_t i = 0; i < n; ++i) {
      next[i] /= g;
      change = std::max(change, std::abs(std::log(std::max(next[i], 1e-300)) - std::log(std::max(pi[i], 1e-300))));
    }
    pi = next;
    if (change < 1e-12) break;
  }
  std::vector<double> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = std::log(std::max(pi[i], 1e-300));
  return out;
}

}  // namespace lucent::analysis
