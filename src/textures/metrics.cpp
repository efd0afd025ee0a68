#include "textures/metrics.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>

namespace lucent::textures {

namespace {
std::mutex& fftw_planner_mutex() {  // FFTW's planner is not thread-safe; execution is
  static std::mutex m;
  return m;
}

size_t count(const std::vector<uint8_t>& mask) {
  return size_t(std::count_if(mask.begin(), mask.end(), [](uint8_t m) { return m != 0; }));
}
}  // namespace

std::vector<uint8_t> blurred_mask(const MetricImage& im, const MaskOptions& o) {
  const int w = im.width, h = im.height;
  std::vector<uint8_t> out(im.mask.size(), 0);
  if (o.blur_sigma_px <= 0.0) {
    out = im.mask;
    return out;
  }
  const int r = std::max(1, int(std::ceil(3.0 * o.blur_sigma_px)));
  std::vector<double> k(size_t(2 * r + 1));
  double sum = 0;
  for (int i = -r; i <= r; ++i) sum += k[size_t(i + r)] = std::exp(-0.5 * i * i / (o.blur_sigma_px * o.blur_sigma_px));
  for (double& v : k) v /= sum;
  // Separable blur; outside the image counts as background.
  std::vector<double> tmp(size_t(w) * size_t(h), 0.0), blur(tmp.size(), 0.0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int i = -r; i <= r; ++i) {
        const int xx = x + i;
        if (xx >= 0 && xx < w && im.mask[size_t(y) * size_t(w) + size_t(xx)]) s += k[size_t(i + r)];
      }
      tmp[size_t(y) * size_t(w) + size_t(x)] = s;
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      for (int i = -r; i <= r; ++i) {
        const int yy = y + i;
        if (yy >= 0 && yy < h) s += k[size_t(i + r)] * tmp[size_t(yy) * size_t(w) + size_t(x)];
      }
      const size_t p = size_t(y) * size_t(w) + size_t(x);
      out[p] = im.mask[p] && s >= o.keep_above ? 1 : 0;
    }
  return out;
}

Result<double> michelson(const std::vector<float>& values, const std::vector<uint8_t>& mask, double offset) {
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < values.size(); ++i)
    if (mask[i]) {
      lo = std::min(lo, double(values[i]) + offset);
      hi = std::max(hi, double(values[i]) + offset);
    }
  if (lo > hi) return Error::bad_input("Michelson contrast: the mask holds no pixel");
  const double s = hi + lo;
  if (!(s > 0.0)) return 0.0;
  return (hi - lo) / s;
}

double masked_median(const std::vector<float>& values, const std::vector<uint8_t>& mask) {
  std::vector<float> v;
  for (size_t i = 0; i < values.size(); ++i)
    if (mask[i]) v.push_back(values[i]);
  if (v.empty()) return 0.0;
  const size_t mid = (v.size() - 1) / 2;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(mid), v.end());
  return v[mid];
}

struct SubbandAnalyzer::Impl {
  int w = 0, h = 0, cw = 0;
  float* real = nullptr;
  fftwf_complex* spectrum = nullptr;
  fftwf_complex* work = nullptr;
  fftwf_plan forward = nullptr, inverse = nullptr;
  std::vector<std::vector<float>> gains;  // per band, h x cw
  ~Impl() {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    if (forward) fftwf_destroy_plan(forward);
    if (inverse) fftwf_destroy_plan(inverse);
    fftwf_free(real);
    fftwf_free(spectrum);
    fftwf_free(work);
  }
};

Status SubbandAnalyzer::check(int w, int h, const FilterBank& bank) {
  char buf[200];
  if (w < 2 || h < 2) return Error::bad_input("sub-band contrast: the render must be at least 2 x 2 pixels");
  if (!(bank.fwhm > 0.0) || !std::isfinite(bank.fwhm)) return Error::bad_input("filter bank: the band width must be positive");
  for (size_t k = 0; k < bank.centres.size(); ++k)
    if (!(bank.centres[k] > 0.0) || bank.centres[k] > 0.5 * w) {
      std::snprintf(buf, sizeof buf, "filter bank: band %zu's centre %g cycles/image is not inside (0, %g], the Nyquist "
                    "frequency of a %d-pixel-wide render", k + 1, bank.centres[k], 0.5 * w, w);
      return Error::bad_input(buf);
    }
  return {};
}

Result<SubbandAnalyzer> SubbandAnalyzer::make(int w, int h, const FilterBank& bank) {
  if (Status fits = check(w, h, bank); !fits) return fits.error();
  SubbandAnalyzer a;
  a.impl_ = new Impl;
  Impl& m = *a.impl_;
  m.w = w;
  m.h = h;
  m.cw = w / 2 + 1;
  const size_t n = size_t(w) * size_t(h), nc = size_t(h) * size_t(m.cw);
  m.real = fftwf_alloc_real(n);
  m.spectrum = fftwf_alloc_complex(nc);
  m.work = fftwf_alloc_complex(nc);
  {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    m.forward = fftwf_plan_dft_r2c_2d(h, w, m.real, m.spectrum, FFTW_ESTIMATE);
    m.inverse = fftwf_plan_dft_c2r_2d(h, w, m.work, m.real, FFTW_ESTIMATE);
  }
  if (!m.forward || !m.inverse) return Error::runtime("FFTW: no plan for this image size");
  const double sigma = bank.fwhm / (2.0 * std::sqrt(2.0 * std::log(2.0)));
  for (double c : bank.centres) {
    std::vector<float> g(nc);
    for (int y = 0; y < h; ++y) {
      const double ky = (y <= h / 2 ? y : y - h) * double(w) / double(h);
      for (int x = 0; x < m.cw; ++x) {
        const double f = std::sqrt(double(x) * x + ky * ky);
        g[size_t(y) * size_t(m.cw) + size_t(x)] = float(std::exp(-0.5 * (f - c) * (f - c) / (sigma * sigma)));
      }
    }
    g[0] = 0.0f;  // zero mean
    m.gains.push_back(std::move(g));
  }
  return a;
}

SubbandAnalyzer::~SubbandAnalyzer() { delete impl_; }
SubbandAnalyzer::SubbandAnalyzer(SubbandAnalyzer&& o) noexcept : impl_(o.impl_) { o.impl_ = nullptr; }

std::vector<float> SubbandAnalyzer::subband(const std::vector<float>& values, size_t band) {
  Impl& m = *impl_;
  const size_t n = size_t(m.w) * size_t(m.h), nc = size_t(m.h) * size_t(m.cw);
  std::copy(values.begin(), values.begin() + std::ptrdiff_t(n), m.real);
  fftwf_execute(m.forward);
  const std::vector<float>& g = m.gains[band];
  const float scale = 1.0f / float(n);
  for (size_t i = 0; i < nc; ++i) {
    m.work[i][0] = m.spectrum[i][0] * g[i] * scale;
    m.work[i][1] = m.spectrum[i][1] * g[i] * scale;
  }
  fftwf_execute(m.inverse);
  return std::vector<float>(m.real, m.real + n);
}

Result<ContrastScore> SubbandAnalyzer::score(const MetricImage& im, const std::vector<uint8_t>& mmask) {
  Impl& m = *impl_;
  const size_t n = size_t(m.w) * size_t(m.h), nc = size_t(m.h) * size_t(m.cw);
  if (im.width != m.w || im.height != m.h || im.value.size() != n || mmask.size() != n)
    return Error::runtime("sub-band contrast: the image does not match the analyzer's size");
  const size_t inside = count(mmask);
  if (inside == 0)
    return Error::bad_input("sub-band contrast: the blurred object mask is empty (the object covers too few pixels "
                            "of the render; make the render larger or the mask blur smaller)");
  double mean = 0;
  for (size_t i = 0; i < n; ++i)
    if (mmask[i]) mean += im.value[i];
  mean /= double(inside);
  auto rms_of = [&](const float* v, double offset) {
    double s = 0, s2 = 0;
    for (size_t i = 0; i < n; ++i)
      if (mmask[i]) {
        const double x = double(v[i]) + offset;
        s += x;
        s2 += x * x;
      }
    const double mu = s / double(inside), var = std::max(0.0, s2 / double(inside) - mu * mu);
    return mean > 0.0 ? std::sqrt(var) / mean : 0.0;
  };
  ContrastScore out;
  Result<double> c0 = michelson(im.value, mmask, 0.0);
  if (!c0) return c0.error();
  out.michelson.push_back(*c0);
  out.rms.push_back(rms_of(im.value.data(), 0.0));
  // The object's outline is a step the band-pass would turn into rings: fill the background with
  // the object's mean (measured over the whole object mask, not only the shrunk one).
  double obj_mean = 0;
  size_t obj_n = 0;
  for (size_t i = 0; i < n; ++i)
    if (im.mask[i]) {
      obj_mean += im.value[i];
      ++obj_n;
    }
  obj_mean = obj_n ? obj_mean / double(obj_n) : 0.0;
  for (size_t i = 0; i < n; ++i) m.real[i] = im.mask[i] ? im.value[i] : float(obj_mean);
  fftwf_execute(m.forward);
  const float scale = 1.0f / float(n);
  std::vector<float> band(n);
  for (const std::vector<float>& g : m.gains) {
    for (size_t i = 0; i < nc; ++i) {
      m.work[i][0] = m.spectrum[i][0] * g[i] * scale;
      m.work[i][1] = m.spectrum[i][1] * g[i] * scale;
    }
    fftwf_execute(m.inverse);  // writes m.real
    std::copy(m.real, m.real + n, band.begin());
    Result<double> c = michelson(band, mmask, mean);
    if (!c) return c.error();
    out.michelson.push_back(*c);
    out.rms.push_back(rms_of(band.data(), 0.0));
  }
  // The forward input was overwritten by the inverse transforms; nothing else reads it.
  for (double c : out.michelson) out.michelson_mean += c;
  for (double c : out.rms) out.rms_mean += c;
  out.michelson_mean /= double(out.michelson.size());
  out.rms_mean /= double(out.rms.size());
  return out;
}

Result<double> shading_pattern_index(const MetricImage& a, const MetricImage& b) {
  if (a.width != b.width || a.height != b.height || a.value.size() != b.value.size())
    return Error::runtime("shading-pattern index: the renders differ in size");
  const size_t inside = count(a.mask);
  if (inside == 0) return Error::bad_input("shading-pattern index: the object mask holds no pixel");
  const double ma = masked_median(a.value, a.mask), mb = masked_median(b.value, a.mask);
  size_t differ = 0;
  for (size_t i = 0; i < a.value.size(); ++i)
    if (a.mask[i] && ((a.value[i] > ma) != (b.value[i] > mb))) ++differ;
  return double(differ) / double(inside);
}

}  // namespace lucent::textures
