// GLSL sources of the stimulus shader: the GPU twin of shading.cpp and ward.h.
#pragma once

#include <string>

#include "render/effects.h"

namespace lucent {

std::string stimulus_vertex_source();
// The fragment shader with the variant's #defines in its preamble.
std::string stimulus_fragment_source(Effects effects);
// The depth-only program that draws the shadow map from a directional light.
std::string depth_vertex_source();
std::string depth_fragment_source();
// The box filter of supersampling: a full-screen triangle (no vertex buffer) whose fragments each
// average u_n x u_n texels of u_source, the image drawn at u_n times the size.
std::string box_filter_vertex_source();
std::string box_filter_fragment_source();
// GLSL's twin of core/colour.h's srgb_encode (clamped to [0, 1] first), for the shaders that
// write display images.
const char* glsl_srgb_encode();

}  // namespace lucent
