// Only the effects a stimulus calls for, decided by measurement (`lucent render --effects auto`):
// each optional effect of the shader (specular, texture, ambient, shadows, occlusion) is left out in turn on a
// small probe render, and it stays out when the image changes by less than the tolerance against
// the all-effects render. The mode (opaque, reversed, translucent) and the lighting are the
// stimulus's own and are never dropped.
#pragma once

#include <string>
#include <vector>

#include "core/result.h"
#include "render/effects.h"
#include "render/stimulus_file.h"
#include "render/stimulus_renderer.h"

namespace lucent {

struct EffectChoice {
  Effects full, chosen;
  struct Item {
    std::string name;
    double difference = 0;  // relative RMSE of the probe without it against the full probe
    bool kept = true;
  };
  std::vector<Item> items;
  double difference = 0;            // of the chosen set against the full one, on the probe
  double ms_full = 0, ms_chosen = 0;  // median frame times at the stimulus's own size
};

// Relative RMSE of b against a over the pixels a covers (alpha > 0), RGB: sqrt(mean((a - b)^2)) / mean(a).
double relative_difference(const Image& a, const Image& b);

// Leaves out, one at a time and smallest first, each effect whose omission (with those already
// left out) keeps the probe within `tolerance` of the full render. Needs a current GL context.
Result<EffectChoice> choose_effects(StimulusRenderer& renderer, const LoadedStimulus& stim, double tolerance,
                                    RenderSize probe = {160, 120}, int timed_frames = 5);

}  // namespace lucent
