#include "pathtrace/compare.h"
#include "core/colour.h"

#include <algorithm>
#include <cmath>
#include <deque>

#include "textures/eq2.h"
#include "textures/metrics.h"

namespace lucent::pathtrace {

namespace {

double lum(const Image& im, size_t i) {
  return 0.2126 * im.pixels[i * 4] + 0.7152 * im.pixels[i * 4 + 1] + 0.0722 * im.pixels[i * 4 + 2];
}

// Display values as the metrics read them: luminance times `exposure`, clamped, sRGB-encoded.
textures::MetricImage metric_image(const Image& im, const std::vector<uint8_t>& mask, double scale, double exposure) {
  textures::MetricImage m;
  m.width = im.width;
  m.height = im.height;
  m.mask = mask;
  m.value.assign(mask.size(), 0.0f);
  for (size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) m.value[i] = srgb_encode(float(std::clamp(scale * exposure * lum(im, i), 0.0, 1.0)));
  return m;
}

double mean_michelson(const textures::MetricImage& m) {
  textures::FilterBank bank;
  bank.centres.clear();
  const double k = double(m.width) / 512.0;  // the paper's bank (for 512 px) scaled to this width
  for (int i = 1; i <= 9; ++i)
    if (20.0 * i * k < 0.5 * m.width) bank.centres.push_back(20.0 * i * k);
  bank.fwhm = std::max(20.0 * k, 1.0);
  const std::vector<uint8_t> inner = textures::blurred_mask(m, {});
  bool any = false;
  for (uint8_t v : inner) any = any || v;
  const std::vector<uint8_t>& use = any ? inner : m.mask;
  if (bank.centres.empty()) {
    Result<double> c = textures::michelson(m.value, use);
    return c ? *c : 0.0;
  }
  Result<textures::SubbandAnalyzer> a = textures::SubbandAnalyzer::make(m.width, m.height, bank);
  if (!a) return 0.0;
  Result<textures::ContrastScore> s = a->score(m, use);
  return s ? s->michelson_mean : 0.0;
}

// Mean luminance (times scale) at chessboard distance 1..8 inside the silhouette, over the
// object's mean.
std::vector<double> edge_profile(const Image& im, const std::vector<uint8_t>& mask, double scale) {
  const int w = im.width, h = im.height;
  std::vector<int> dist(mask.size(), -1);
  std::deque<size_t> q;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * size_t(w) + size_t(x);
      if (!mask[i]) continue;
      bool edge = x == 0 || y == 0 || x == w - 1 || y == h - 1;
      for (int dy = -1; dy <= 1 && !edge; ++dy)
        for (int dx = -1; dx <= 1 && !edge; ++dx) edge = !mask[size_t(y + dy) * size_t(w) + size_t(x + dx)];
      if (edge) {
        dist[i] = 1;
        q.push_back(i);
      }
    }
  while (!q.empty()) {
    const size_t i = q.front();
    q.pop_front();
    if (dist[i] >= 8) continue;
    const int x = int(i % size_t(w)), y = int(i / size_t(w));
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
        const size_t j = size_t(yy) * size_t(w) + size_t(xx);
        if (mask[j] && dist[j] < 0) {
          dist[j] = dist[i] + 1;
          q.push_back(j);
        }
      }
  }
  std::vector<double> sum(8, 0.0), n(8, 0.0);
  double total = 0, count = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    const double l = scale * lum(im, i);
    total += l;
    ++count;
    if (dist[i] >= 1 && dist[i] <= 8) {
      sum[size_t(dist[i] - 1)] += l;
      n[size_t(dist[i] - 1)] += 1;
    }
  }
  const double mean = count > 0 ? total / count : 0.0;
  std::vector<double> p(8, 0.0);
  for (size_t k = 0; k < 8; ++k) p[k] = n[k] > 0 && mean > 0 ? sum[k] / n[k] / mean : 0.0;
  return p;
}

}  // namespace

ScaledError scaled_error(const Image& r, const Image& x) {
  ScaledError e;
  const size_t n = size_t(r.width) * size_t(r.height);
  if (r.channels != 4 || x.channels != 4 || x.pixels.size() != r.pixels.size()) return e;
  double rx = 0, xx = 0, rr = 0;
  size_t count = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!(r.pixels[i * 4 + 3] > 0.5f)) continue;
    ++count;
    for (size_t c = 0; c < 3; ++c) {
      const double a = r.pixels[i * 4 + c], b = x.pixels[i * 4 + c];
      rx += a * b;
      xx += b * b;
      rr += a * a;
    }
  }
  if (count == 0) return e;
  e.scale = xx > 0 ? rx / xx : 1.0;
  // |s x - r|^2 summed = rr - 2 s rx + s^2 xx, with s = rx / xx: rr - rx^2 / xx.
  const double se = std::max(0.0, xx > 0 ? rr - rx * rx / xx : rr);
  e.rmse = std::sqrt(se / double(3 * count));
  const double rms = std::sqrt(rr / double(3 * count));
  e.relative_rmse = rms > 0 ? e.rmse / rms : 0.0;
  e.unscaled_relative_rmse = rr > 0 ? std::sqrt(std::max(0.0, xx - 2.0 * rx + rr) / rr) : 0.0;
  return e;
}

double reference_exposure(const Image& r) {
  std::vector<double> y;
  for (size_t i = 0; i + 3 < r.pixels.size(); i += 4)
    if (r.pixels[i + 3] > 0.5f) y.push_back(lum(r, i / 4));
  if (y.empty()) return 1.0;
  const size_t k = std::min(y.size() - 1, size_t(0.99 * double(y.size())));
  std::nth_element(y.begin(), y.begin() + std::ptrdiff_t(k), y.end());
  return y[k] > 0 && std::isfinite(y[k]) ? 1.0 / y[k] : 1.0;
}

Result<Comparison> compare_images(const Image& r, const Image& x) {
  if (r.width != x.width || r.height != x.height || r.channels != 4 || x.channels != 4)
    return Error::bad_input("compare: the images differ in size or are not RGBA");
  const size_t n = size_t(r.width) * size_t(r.height);
  std::vector<uint8_t> mask(n, 0);
  for (size_t i = 0; i < n; ++i) mask[i] = r.pixels[i * 4 + 3] > 0.5f;
  if (std::find(mask.begin(), mask.end(), 1) == mask.end()) return Error::bad_input("compare: the reference shows no object");
  const ScaledError se = scaled_error(r, x);
  Comparison c;
  c.scale = se.scale;
  c.rmse = se.rmse;
  c.relative_rmse = se.relative_rmse;
  c.unscaled_relative_rmse = se.unscaled_relative_rmse;
  // Cues on display values, both at the reference's exposure.
  const double exposure = reference_exposure(r);
  const textures::MetricImage mr = metric_image(r, mask, 1.0, exposure), mx = metric_image(x, mask, c.scale, exposure);
  double dd = 0, dn = 0;
  for (size_t i = 0; i < n; ++i)
    if (mask[i]) {
      const double d = double(mr.value[i]) - double(mx.value[i]);
      dd += d * d;
      ++dn;
    }
  c.display_rmse = dn > 0 ? std::sqrt(dd / dn) : 0.0;
  c.michelson_reference = mean_michelson(mr);
  c.michelson_approx = mean_michelson(mx);
  Result<double> spi = textures::shading_pattern_index(mr, mx);
  c.shading_pattern_index = spi ? *spi : 0.0;
  c.edge_reference = edge_profile(r, mask, 1.0);
  c.edge_approx = edge_profile(x, mask, c.scale);
  double ed = 0;
  for (size_t i = 0; i < 8; ++i) ed += (c.edge_reference[i] - c.edge_approx[i]) * (c.edge_reference[i] - c.edge_approx[i]);
  c.edge_rmse = std::sqrt(ed / 8.0);
  double inter = 0, uni = 0;
  for (size_t i = 0; i < n; ++i) {
    const bool b = x.pixels[i * 4 + 3] > 0.5f;
    inter += mask[i] && b;
    uni += mask[i] || b;
  }
  c.silhouette_iou = uni > 0 ? inter / uni : 1.0;
  return c;
}

Image error_map(const Image& r, const Image& x, double scale, double full_scale) {
  Image out(r.width, r.height, 3, 0.0f);
  const size_t n = size_t(r.width) * size_t(r.height);
  double rr = 0, count = 0;
  for (size_t i = 0; i < n; ++i)
    if (r.pixels[i * 4 + 3] > 0.5f) {
      rr += lum(r, i) * lum(r, i);
      ++count;
    }
  const double rms = count > 0 ? std::sqrt(rr / count) : 1.0;
  for (size_t i = 0; i < n; ++i) {
    double d = 0;
    for (size_t c = 0; c < 3; ++c) d += std::abs(scale * x.pixels[i * 4 + c] - r.pixels[i * 4 + c]) / 3.0;
    const float v = float(std::clamp(d / (full_scale * rms), 0.0, 1.0));
    // black - red - yellow - white
    out.pixels[i * 3] = std::min(1.0f, 3.0f * v);
    out.pixels[i * 3 + 1] = std::clamp(3.0f * v - 1.0f, 0.0f, 1.0f);
    out.pixels[i * 3 + 2] = std::clamp(3.0f * v - 2.0f, 0.0f, 1.0f);
  }
  return out;
}

}  // namespace lucent::pathtrace
