// Fitting the real-time shader to the physics (the first paper's closing demand that its
// parameters "should be verified"): the material parameters of Ward with (reversed) diffuse that
// bring the shader's image closest to the path-traced reference, by a bounded derivative-free
// optimiser (NLopt's BOBYQA), and the error that remains. The shader's image is the C++ twin over
// a G-buffer the GPU rendered once (shade_gbuffer: the same formula as the GLSL), so each
// evaluation costs one CPU shading pass.
#pragma once

#include <string>
#include <vector>

#include "core/image.h"
#include "core/result.h"
#include "render/stimulus_renderer.h"

namespace lucent::pathtrace {

struct FitOptions {
  int max_evaluations = 400;
  // Parameters that are fitted; the others keep the scene's values.
  bool rho_d = true, rho_s = true, alpha = true, absorption = true, incident = true, ambient = true;
};

struct FitResult {
  ward::Material start, fitted;
  double error_start = 0, error_fitted = 0;  // relative RMSE after the best exposure scale
  double scale = 1;                          // that scale, for the fitted material
  int evaluations = 0;
  double seconds = 0;
  std::string stopped;                       // NLopt's reason
};

// `gbuffer` from StimulusRenderer::render(scene, size, true) of a variant with the mode's
// ReversedDiffuse bit and Specular and Ambient on; `reference` linear RGBA of the same size.
Result<FitResult> fit_shader(const Image& reference, const RenderOutput& gbuffer, const StimulusScene& scene,
                             const FitOptions& options = {});

}  // namespace lucent::pathtrace
