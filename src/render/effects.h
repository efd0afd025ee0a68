// Shader variants: a stimulus declares the effects it needs and the renderer compiles just those
// terms, one program per combination (see shading_glsl.cpp).
//
//   bit  effect            when it is on                    when it is off
//   0    ReversedDiffuse   Eq. 3/7: L_i - a L_i - diffuse   Eq. 6: + diffuse (opaque)
//   1    Specular          + Ward's lobe                    no specular term at all
//   2    Texture           albedo *= texture(uv)            albedo = base colour
//   3    Environment       SH irradiance + prefiltered map  one directional light
//   4    Ambient           + k_a rho_d albedo               no ambient term
//   5    Translucent       diffuse + the back form through  (bit 0 decides)
//                          the thickness with the phase
//                          lobe (wins over bit 0)
//   6    Shadows           a depth map from the directional no shadows; translucent light
//                          light: visibility of its direct from behind through the vertex
//                          light, the translucent back      thickness
//                          form's path through the object
//   7    Occlusion         ambient and environment diffuse  unoccluded
//                          times the AO of Eq. 1 at each
//                          vertex (the diffused booth)
//
// Every one of the 256 combinations is valid (tests compile them all). A ninth, internal bit
// adds the G-buffer outputs that tests compare with the C++ twin.
#pragma once

#include <cstdint>
#include <string>

namespace lucent {

struct Effects {
  enum Bit : uint32_t {
    ReversedDiffuse = 1u << 0,
    Specular = 1u << 1,
    Texture = 1u << 2,
    Environment = 1u << 3,
    Ambient = 1u << 4,
    Translucent = 1u << 5,
    Shadows = 1u << 6,
    Occlusion = 1u << 7,
    GBuffer = 1u << 8,  // internal: tests and the CPU twin read these outputs
  };
  static constexpr uint32_t kUserBits = 0xff;
  static constexpr uint32_t kVariantCount = 256;

  uint32_t bits = 0;

  bool has(Bit b) const { return (bits & b) != 0; }
  Effects with(Bit b, bool on = true) const { return {on ? (bits | b) : (bits & ~uint32_t(b))}; }
  bool operator==(const Effects&) const = default;

  // "#define LUCENT_REVERSED 1\n..." for the GLSL preamble.
  std::string defines() const {
    std::string s;
    if (has(ReversedDiffuse)) s += "#define LUCENT_REVERSED 1\n";
    if (has(Specular)) s += "#define LUCENT_SPECULAR 1\n";
    if (has(Texture)) s += "#define LUCENT_TEXTURE 1\n";
    if (has(Environment)) s += "#define LUCENT_ENVIRONMENT 1\n";
    if (has(Ambient)) s += "#define LUCENT_AMBIENT 1\n";
    if (has(Translucent)) s += "#define LUCENT_TRANSLUCENT 1\n";
    if (has(Shadows)) s += "#define LUCENT_SHADOWS 1\n";
    if (has(Occlusion)) s += "#define LUCENT_OCCLUSION 1\n";
    if (has(GBuffer)) s += "#define LUCENT_GBUFFER 1\n";
    return s;
  }
  // "reversed+specular+environment" (or "opaque" alone) for logs and file names.
  std::string name() const {
    std::string s = has(Translucent) ? "translucent" : has(ReversedDiffuse) ? "reversed" : "opaque";
    if (has(Specular)) s += "+specular";
    if (has(Texture)) s += "+texture";
    s += has(Environment) ? "+environment" : "+directional";
    if (has(Ambient)) s += "+ambient";
    if (has(Shadows)) s += "+shadows";
    if (has(Occlusion)) s += "+occlusion";
    if (has(GBuffer)) s += "+gbuffer";
    return s;
  }
};

}  // namespace lucent
