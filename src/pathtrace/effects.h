// Simulate only the effects a scene calls for, and measure what leaving each out costs: per
// effect the scene has (scattering beyond 1, 2, 4 events, the boundary's refraction and Fresnel,
// the anisotropic phase, shadows, interreflection, the environment's detail) the image error when
// it is left out and the render time, against a full render of the same size, beside the noise
// floor (a second full render with another seed). An effect the scene does not have is not
// listed (a non-scattering medium has no orders, an index-matched one no boundary, g = 0 no
// anisotropy, a lamp no environment detail).
#pragma once

#include <string>
#include <vector>

#include "pathtrace/path_tracer.h"

namespace lucent::pathtrace {

struct EffectCost {
  std::string name;        // "scattering beyond 1", "boundary", ...
  Physics physics;         // the full physics with this effect left out
  double error = 0;        // relative RMSE (no exposure scale) against the full render
  double contribution = 0; // the error with the noise taken out: sqrt(max(0, error^2 - noise_floor^2))
  double seconds = 0;      // of the render without the effect
};

struct EffectReport {
  double full_seconds = 0;
  double noise_floor = 0;  // relative RMSE of a second full render (another seed)
  std::vector<EffectCost> effects;
};

// The effects the scene has, each with the physics that leaves it out.
std::vector<EffectCost> scene_effects(const ReferenceScene& scene);

// Renders the full physics twice and each reduced physics once at `spp`.
Result<EffectReport> measure_effects(const ReferenceScene& scene, const ReferenceOptions& options, int spp,
                                     const std::string& source, const Control& control = {});

// The physics that leaves out every effect whose contribution is at most `tolerance`
// (scattering orders: the fewest of 1, 2, 4 that stays within it). Two independent renders differ
// by the noise of both, so error^2 = bias^2 + noise_floor^2 in expectation.
Physics choose_physics(const EffectReport& report, double tolerance);

// Parses "orders=N,no-boundary,no-anisotropy,no-shadows,no-interreflection,no-environment-detail"
// (any subset; "all" for the full physics).
Result<Physics> parse_physics(const std::string& list);

}  // namespace lucent::pathtrace
