#include "analysis/plots.h"

#include <plplot.h>

#include <algorithm>
#include <cmath>

#include "core/atomic_file.h"

namespace lucent::analysis {

namespace {
double quantile(const std::vector<double>& sorted, double q) {  // linear interpolation (type 7)
  if (sorted.empty()) return 0;
  const double h = (double(sorted.size()) - 1) * q;
  const size_t lo = size_t(std::floor(h)), hi = std::min(sorted.size() - 1, lo + 1);
  return sorted[lo] + (h - double(lo)) * (sorted[hi] - sorted[lo]);
}
}  // namespace

BoxStats box_stats(std::vector<double> v) {
  BoxStats b;
  b.n = v.size();
  if (v.empty()) return b;
  std::sort(v.begin(), v.end());
  b.q1 = quantile(v, 0.25);
  b.median = quantile(v, 0.5);
  b.q3 = quantile(v, 0.75);
  const double lo_fence = b.q1 - 1.5 * (b.q3 - b.q1), hi_fence = b.q3 + 1.5 * (b.q3 - b.q1);
  b.min = b.q1;
  b.max = b.q3;
  for (double x : v) {
    if (x < lo_fence || x > hi_fence) b.outliers.push_back(x);
    else b.min = std::min(b.min, x), b.max = std::max(b.max, x);
  }
  return b;
}

namespace {

// One figure into `file` through PLplot device `device`.
void draw(const Analysis& an, const std::string& geometry, const char* device, const std::string& file) {
  const auto& P = an.protocol;
  std::vector<std::string> conds;  // lighting/area/view, in protocol order
  for (const auto& part : P.parts)
    for (const auto& l : part.lightings)
      for (const auto& a : part.areas) conds.push_back(l + "/" + a + "/" + part.view);
  const double lo_y = P.min_rating() - 0.5, hi_y = P.max_rating() + 0.5;
  plsdev(device);
  plsfnam(file.c_str());
  plspage(0, 0, 1200, 560, 0, 0);
  plscolbg(255, 255, 255);
  plscol0(1, 0, 0, 0);          // axes and text
  plscol0(2, 120, 120, 120);    // texture 0 (none)
  plscol0(3, 214, 39, 40);      // texture 1
  plscol0(4, 31, 119, 180);     // texture 2
  plscol0(5, 44, 160, 44);      // more textures
  plinit();
  pladv(0);
  plvpor(0.08, 0.98, 0.24, 0.88);
  plwind(0.0, double(conds.size()), lo_y, hi_y);
  plcol0(1);
  plbox("bc", 1.0, 0, "bcnstv", 1.0, 0);
  pllab("", "rating", ("Ratings of the " + geometry).c_str());
  plschr(0, 0.7);
  plmtex("t", 0.5, 0.0, 0.0, "participants' means; box: quartiles, line: median, whiskers: 1.5 IQR");
  plschr(0, 1.0);
  const size_t nt = P.textures.size();
  const double w = 0.8 / double(nt);
  for (size_t c = 0; c < conds.size(); ++c) {
    std::string label = conds[c];
    std::replace(label.begin(), label.end(), '/', ' ');
    plcol0(1);
    plschr(0, 0.75);
    plmtex("b", 1.5 + 1.4 * double(c % 2), (double(c) + 0.5) / double(conds.size()), 0.5, label.c_str());
    plschr(0, 1.0);
    for (size_t t = 0; t < nt; ++t) {
      auto s = an.distributions.find(geometry + "/" + P.textures[t]);
      if (s == an.distributions.end()) continue;
      auto d = s->second.find(conds[c]);
      if (d == s->second.end() || d->second.empty()) continue;
      const BoxStats b = box_stats(d->second);
      const double x0 = double(c) + 0.1 + w * double(t), x1 = x0 + w * 0.85, xm = 0.5 * (x0 + x1);
      plcol0(PLINT(2 + std::min<size_t>(t, 3)));
      PLFLT bx[5] = {x0, x1, x1, x0, x0}, by[5] = {b.q1, b.q1, b.q3, b.q3, b.q1};
      plline(5, bx, by);
      PLFLT mx[2] = {x0, x1}, my[2] = {b.median, b.median};
      plwidth(2.5);
      plline(2, mx, my);
      plwidth(1.0);
      PLFLT wx[2] = {xm, xm}, w1[2] = {b.q3, b.max}, w2[2] = {b.q1, b.min};
      plline(2, wx, w1);
      plline(2, wx, w2);
      for (double o : b.outliers) {
        PLFLT ox = xm, oy = o;
        plpoin(1, &ox, &oy, 4);
      }
    }
  }
  // Legend: the texture levels.
  for (size_t t = 0; t < nt; ++t) {
    plcol0(PLINT(2 + std::min<size_t>(t, 3)));
    plmtex("t", 0.5, 0.62 + 0.12 * double(t), 0.0, P.textures[t].c_str());
  }
  plend1();
}

}  // namespace

Result<std::vector<std::filesystem::path>> write_box_plots(const Analysis& an, const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& g : an.protocol.geometries) {
    for (auto [device, ext] : {std::pair{"pngcairo", ".png"}, std::pair{"svg", ".svg"}}) {
      const std::filesystem::path file = dir / ("boxplot_" + g + ext);
      Status s = write_atomically(file, [&](const std::filesystem::path& tmp) -> Status {
        draw(an, g, device, tmp.string());
        if (!std::filesystem::exists(tmp) || std::filesystem::file_size(tmp) == 0)
          return Error::runtime(file.string() + ": PLplot wrote nothing (is plplot-driver-cairo installed?)");
        return {};
      });
      if (!s) return s.error();
      files.push_back(file);
    }
  }
  return files;
}

}  // namespace lucent::analysis
