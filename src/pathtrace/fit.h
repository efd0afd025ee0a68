// Fitting the real-time shader to the physics (the first paper's closing demand that its
// parameters "should be verified"): the material parameters of Ward with (reversed) diffuse, or
// of the translucent mode (with its boundary's roughness and the back form's share), that bring
// the shader's image closest to the path-traced reference, by a bounded derivative-free optimiser
// (NLopt's BOBYQA), and the error that remains. The shader's image is the C++ twin over a G-buffer
// the GPU rendered once (shade_gbuffer: the same formula as the GLSL), n times the reference's
// size each way and box-filtered to it (the n x n samples per pixel a stimulus is drawn with), so
// each evaluation costs one CPU shading pass.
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
  // The translucent mode's own (its boundary stands for Ward's rho_s and alpha there).
  bool boundary_roughness = true, back_share = true;
};

struct FitResult {
  ward::Material start, fitted;
  Translucency start_medium, fitted_medium;  // the translucent mode's boundary and back share
  double error_start = 0, error_fitted = 0;  // relative RMSE after the best exposure scale
  double scale = 1;                          // that scale, for the fitted material
  int evaluations = 0;
  double seconds = 0;
  std::string stopped;                       // NLopt's reason
};

// `gbuffer` from StimulusRenderer::render(scene, size x n, true) of a variant with the mode's
// ReversedDiffuse or Translucent bit and Specular and Ambient on; `reference` linear RGBA of
// `size`: the G-buffer is n times its width and height (n >= 1).
Result<FitResult> fit_shader(const Image& reference, const RenderOutput& gbuffer, const StimulusScene& scene,
                             const FitOptions& options = {});

}  // namespace lucent::pathtrace
