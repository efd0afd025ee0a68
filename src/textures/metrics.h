// The two indexes of the printing paper's §3.3, computed on display values (the sRGB-encoded
// luminance in [0, 1] that a rendered 8-bit image holds, divided by 255).
//
// Metric 1, sub-band Michelson contrast: the image plus nine Gaussian band-pass sub-bands made in
// the frequency domain, each's Michelson contrast C = (Imax - Imin) / (Imax + Imin) inside a
// blurred (shrunk) object mask, averaged over the ten. A band-pass image has zero mean, so a
// sub-band's contrast is taken on the sub-band plus the mean display value inside the mask.
//
// The filter bank (FilterBank, defaults): radial frequency f in cycles per image width (for a
// W x H image, f = sqrt(kx^2 + (ky W / H)^2) with kx, ky the FFT's integer frequencies); band k has
// the gain exp(-(f - c_k)^2 / (2 sigma^2)) with centres c_k = 20 k (k = 1..9) and a full width at
// half maximum of 20 cycles per image (the paper's "bandwidth of 20"), sigma = 20 / 2.3548; the
// gain at f = 0 is set to zero so that every sub-band has zero mean. Centres above the Nyquist
// frequency (W / 2) are refused.
//
// Metric 2, shading-pattern index: inside the object mask, each image is split at its own median
// into light (> median) and dark (<= median); the index is the share of mask pixels whose class
// differs from the untextured render's.
#pragma once

#include <cstdint>
#include <vector>

#include "core/image.h"
#include "core/result.h"

namespace lucent::textures {

struct FilterBank {
  std::vector<double> centres{20, 40, 60, 80, 100, 120, 140, 160, 180};  // cycles per image width
  double fwhm = 20;                                                       // cycles per image width
};

// The metric's view of a render: display values (1 channel) and the object mask (1 = object).
struct MetricImage {
  int width = 0, height = 0;
  std::vector<float> value;   // display value in [0, 1], rows top to bottom
  std::vector<uint8_t> mask;  // object pixels
};

struct MaskOptions {
  double blur_sigma_px = 4.0;  // Gaussian blur of the object mask ...
  double keep_above = 0.99;    // ... and the pixels where it stays above this are measured
};

// The shrunk mask of metric 1: the object mask blurred, then thresholded.
std::vector<uint8_t> blurred_mask(const MetricImage& image, const MaskOptions& options);

// Michelson contrast of `values` inside `mask` plus `offset`; 0 when Imax + Imin <= 0. Refused
// when the mask is empty.
Result<double> michelson(const std::vector<float>& values, const std::vector<uint8_t>& mask, double offset = 0.0);

struct ContrastScore {
  std::vector<double> michelson;  // [0]: the image itself, [1..]: the sub-bands
  std::vector<double> rms;        // the same images' RMS contrast: std / mean display value
  double michelson_mean = 0, rms_mean = 0;
};

// Reusable FFTW plans and filter gains for one image size and bank (not thread-safe: one per thread).
class SubbandAnalyzer {
 public:
  static Result<SubbandAnalyzer> make(int width, int height, const FilterBank& bank);
  // What make refuses (a render under 2 x 2, a band outside (0, Nyquist]), without building it.
  static Status check(int width, int height, const FilterBank& bank);
  ~SubbandAnalyzer();
  SubbandAnalyzer(SubbandAnalyzer&&) noexcept;
  SubbandAnalyzer& operator=(SubbandAnalyzer&&) = delete;
  SubbandAnalyzer(const SubbandAnalyzer&) = delete;

  // Metric 1 on `image` with `metric_mask` (the blurred mask). Pixels outside the object are set
  // to the mean inside it before filtering, so that the outline's step does not ring into the
  // bands (the blurred mask then removes what is left of it).
  Result<ContrastScore> score(const MetricImage& image, const std::vector<uint8_t>& metric_mask);

  // One sub-band of `values` (band index 0..centres-1), for tests and pictures.
  std::vector<float> subband(const std::vector<float>& values, size_t band);

 private:
  SubbandAnalyzer() = default;
  struct Impl;
  Impl* impl_ = nullptr;
};

// Metric 2. `untextured` and `textured` share the mask. Refused when the mask is empty or the
// sizes differ.
Result<double> shading_pattern_index(const MetricImage& untextured, const MetricImage& textured);

// The median of the values inside the mask (the lower middle one for an even count).
double masked_median(const std::vector<float>& values, const std::vector<uint8_t>& mask);

}  // namespace lucent::textures
