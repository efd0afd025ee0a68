// Texture selection (printing paper §3.3): Eq. 2 over a parameter grid, a render of each
// candidate, metric 1 (sub-band Michelson contrast; texture 1 = lowest) and metric 2 (shading-
// pattern index against the untextured render; texture 2 = largest).
//
// Ties: texture 1 among equal scores (within 1e-12) goes to the larger shading-pattern index,
// texture 2 among equal indexes to the lower contrast score; then to the earlier candidate in
// grid order (threshold ascending, then gamma ascending, for the default grid).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bake/ao_integrator.h"
#include "core/image.h"
#include "core/mesh.h"
#include "core/result.h"
#include "textures/eq2.h"
#include "textures/metrics.h"
#include "textures/selection_render.h"

namespace lucent::textures {

enum class ContrastMetric { Michelson, Rms };

struct SelectionOptions {
  std::vector<Eq2Params> grid = default_grid();
  RenderOptions render;
  FilterBank bank;
  MaskOptions mask;
  float exposure = 0.0f;  // 0: auto_exposure from the untextured render
  ContrastMetric contrast = ContrastMetric::Michelson;  // which contrast picks texture 1
  AoEncoding ao_encoding = AoEncoding::Srgb;            // Eq. 2's gray levels from the AO (eq2.h)
  ViewTransform view;                                   // the display transform (selection_render.h)
  // A second candidate family: Eq. 2 over the same grid applied to this shading map instead of the
  // AO (pathtrace/shading_bake.h: the translucent object's own shading; one channel, values in
  // [0, 1], the AO's size). Null: the AO family alone.
  std::shared_ptr<const Image> shading;
  // The paper's planned "combination of the two methods": a texture whose gray level is
  // w I'1 + (1 - w) I'2 of texture 1's and texture 2's Eq. 2 gray levels (before the 8-bit
  // rounding), scored like the candidates but not one of them. Negative: none.
  double combine_weight = 0.5;
  int combine_first = -1, combine_second = -1;  // grid indices to combine instead of texture 1 and 2
  bool keep_renders = true;  // keep each candidate's display image (for files and the contact sheet)
  std::function<void(const char* phase, double fraction)> progress{};
  const std::atomic<bool>* cancel = nullptr;  // checked between candidates; the call then fails ("cancelled")
};

struct Candidate {
  Eq2Params params;
  // 0: Eq. 2 of the AO; 1: of the shading map (SelectionOptions::shading).
  int family = 0;
  // The combined texture only: gray level weight x Eq. 2 (params) + (1 - weight) x Eq. 2 (second).
  Eq2Params second;
  int second_family = 0;
  double weight = 1;
  ContrastScore contrast;
  double pattern_index = 0;
  double score = 0;          // the contrast that picks texture 1 (Michelson or RMS mean)
  Image render;              // display RGB, when keep_renders
  MetricImage metric;        // display values and mask, when keep_renders
};

struct SelectionResult {
  std::vector<Candidate> candidates;
  size_t texture1 = 0, texture2 = 0;
  // Texture 1 by each contrast metric (one of them is `texture1`, by the options' metric).
  size_t texture1_michelson = 0, texture1_rms = 0;
  bool has_combined = false;
  Candidate combined;  // texture 1 and 2 combined (SelectionOptions::combine_weight)
  Image untextured_render;
  MetricImage untextured_metric;
  ContrastScore untextured_contrast;
  float exposure = 1;
  size_t object_pixels = 0, metric_pixels = 0;  // object mask, blurred mask
  size_t rays = 0;
  double seconds_frame = 0, seconds_candidates = 0;
};

// Refuses a NaN or infinite AO texel (naming `source` and the texel) and an AO texture with
// more than one channel.
Status check_ao(const Image& ao, const std::string& source);

// The candidate's albedo texture in linear units: Eq. 2, quantised to 8 bits as printed, read as sRGB.
Image candidate_albedo(const Image& ao, const Eq2Params& p, AoEncoding encoding);
// The gray level (0..255) of a candidate (a grid one, or the combined one) for a texel's AO and
// shading values (each family reads its own).
double candidate_gray(const Candidate& c, double ao, double shading, AoEncoding encoding);
// A short name for files and labels: the grid's "t064_g1.50", the shading family's
// "sss_t064_g1.50", the combined "combined_w0.50".
std::string candidate_label(const Candidate& c);

Result<SelectionResult> select_textures(const raytrace::RayScene& scene, const Mesh& mesh, const Image& ao,
                                        const std::string& ao_source, const EnvironmentSampler& env,
                                        const SelectionOptions& options);

// The paper's stated limitation (its textures depend on lighting, viewpoint and geometry), as a
// tool: every candidate scored under `views` views round the object (turned_view of the render's
// view direction) x `lightings` booths, and texture 1 and 2 picked by the mean over those
// conditions and by the worst case (texture 1: the lowest mean / the lowest largest contrast;
// texture 2: the largest mean / the largest smallest pattern index). Condition 0 (view 0, the
// first lighting) is the single-view selection.
enum class RobustRule { Mean, Worst };
struct RobustOptions {
  int views = 1;
  std::vector<std::string> lightings{"diffused"};
  RobustRule rule = RobustRule::Mean;
  bool active() const { return views > 1 || lightings.size() > 1 || lightings.at(0) != "diffused"; }
};
struct RobustResult {
  std::vector<int> view;                // per condition
  std::vector<std::string> lighting;    // per condition
  std::vector<SelectionResult> results; // per condition; renders kept at robust_sheet_factor's size
                                        // but for results[0] (whole, for the contact sheet)
  std::vector<double> mean_contrast, worst_contrast, mean_pattern, worst_pattern;  // per candidate
  size_t texture1_mean = 0, texture1_worst = 0, texture2_mean = 0, texture2_worst = 0;
  int views = 1;
  RobustRule rule = RobustRule::Mean;
  // results[0] with the rule's texture 1 and 2 (and its combined texture): what the package writes.
  SelectionResult chosen;
};
Result<RobustResult> select_robust(const raytrace::RayScene& scene, const Mesh& mesh, const Image& ao,
                                   const std::string& ao_source, const EnvironmentSampler& env,
                                   const SelectionOptions& options, int views, const std::vector<std::string>& lightings,
                                   RobustRule rule);
// How much smaller than the render the robust sheet's tiles are (about 128 pixels wide).
int robust_sheet_factor(int width);
// A label for condition i: "view 1/4, top".
std::string condition_label(const RobustResult& r, size_t i);

// A box-filtered image `factor` times smaller a side (rounded down; columns and rows past a whole
// multiple are dropped). At least one pixel a side: where the factor passes a side, the last row
// or column stands in for the missing ones.
Image downscale(const Image& image, int factor);

// Indices of the winners from scores alone (the tie rules above): used by select_textures.
size_t pick_texture1(const std::vector<Candidate>& c);
size_t pick_texture1_by(const std::vector<Candidate>& c, ContrastMetric metric);
size_t pick_texture2(const std::vector<Candidate>& c);

}  // namespace lucent::textures
