// How far an image is from the reference, in the two ways that matter here: linear RMSE after
// the best exposure scale, and the translucency cues of the printing paper (sub-band Michelson
// contrast, the shading-pattern index of src/textures) and the luminance profile across the
// silhouette edge, each taken on both images.
#pragma once

#include <vector>

#include "core/image.h"
#include "core/result.h"

namespace lucent::pathtrace {

struct Comparison {
  double scale = 1;           // the exposure scale s that minimises |s x - r| over the object
  double rmse = 0;            // linear RGB RMSE after the scale, over the reference's object pixels
  double relative_rmse = 0;   // rmse / RMS of the reference there
  double unscaled_relative_rmse = 0;  // the same without the scale (a missing effect that darkens is an error)
  // RMS difference of display values over the object: luminance after the scale, at the
  // reference's exposure (its 99th percentile at 1), clamped to [0, 1] and sRGB-encoded, as both
  // images would be shown side by side. Noise here is what a viewer sees: the dark parts count.
  double display_rmse = 0;
  double michelson_reference = 0, michelson_approx = 0;  // mean sub-band Michelson contrast
  double shading_pattern_index = 0;  // share of object pixels whose light/dark class differs
  std::vector<double> edge_reference, edge_approx;  // mean luminance at 1..8 px inside the silhouette / object mean
  double edge_rmse = 0;       // RMS difference of the two profiles
  double silhouette_iou = 1;  // intersection over union of the two objects (alpha > 0.5)
};

// The best exposure scale of `approx` against `reference` over the reference's object (alpha >
// 0.5), and the relative linear RMSE after it (RMSE over the reference's RMS): the fast part of
// compare_images, for optimisers. 1 (and scale 1) when the reference covers nothing.
struct ScaledError {
  double scale = 1, rmse = 0, relative_rmse = 1;
  // Without the scale: sqrt(sum |x - r|^2 / sum |r|^2) over RGB (0 where the reference is black).
  double unscaled_relative_rmse = 1;
};
ScaledError scaled_error(const Image& reference, const Image& approx);

// The exposure scale that maps the reference's 99th-percentile luminance over its object (alpha
// > 0.5) to 1 (1 when it covers nothing or is black): where display values and the cues are taken.
double reference_exposure(const Image& reference);

// Both images linear RGBA of the same size; the reference's alpha (> 0.5) is the object. Refused
// when the sizes differ or the reference covers no pixel.
Result<Comparison> compare_images(const Image& reference, const Image& approx);

// |s x - r| per pixel as an RGB heat map (black 0, white at `full_scale` of the reference's RMS).
Image error_map(const Image& reference, const Image& approx, double scale, double full_scale = 0.5);

}  // namespace lucent::pathtrace
