#include "render/shading_glsl.h"

namespace lucent {

std::string stimulus_vertex_source() {
  return R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in float a_thickness;
layout(location = 4) in float a_occlusion;
uniform mat4 u_view_proj;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out float v_thickness;
out float v_occlusion;
void main() {
  v_world = a_position;
  v_normal = a_normal;
  v_uv = a_uv;
  v_thickness = a_thickness;
  v_occlusion = a_occlusion;
  gl_Position = u_view_proj * vec4(a_position, 1.0);
}
)";
}

// Every guard and constant here has its twin in ward.h / shading.cpp; change both or neither.
const char* glsl_srgb_encode() {
  return R"(
float srgb_encode(float x) {
  x = clamp(x, 0.0, 1.0);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}
)";
}

std::string stimulus_fragment_source(Effects effects) {
  return "#version 330 core\n" + effects.defines() + glsl_srgb_encode() + R"(
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in float v_thickness;
in float v_occlusion;
uniform vec3 u_eye;
uniform float u_rho_d, u_rho_s, u_alpha, u_absorption, u_incident, u_ambient;
uniform vec3 u_base_color;
uniform vec3 u_light_dir;
uniform vec3 u_front_light_dir;  // the light on the observer's side (Eq. 3's I_front)
uniform vec3 u_sigma_tr;         // translucent: attenuation per mesh unit of thickness
uniform float u_g;               // translucent: Henyey-Greenstein g
uniform vec3 u_slab_b;           // translucent: 2 z_b per channel (0: Beer-Lambert), not negative
uniform vec3 u_slab_k;           // translucent: 1 - exp(-2 sigma_tr slab_b)
uniform float u_sigma_s;         // translucent: scattering per mesh unit (the lobe fades along the path)
uniform float u_back_weight;     // translucent: the back form's share (shading.h)
uniform float u_ior;             // translucent: the boundary's index, in [1, 4]
uniform float u_back_share;      // translucent: the share of the lit face's diffuse sent through, in [0, 1]
uniform float u_roughness;       // translucent: the boundary's GGX alpha, in [kSmoothAlpha, 1] (dielectric::shading_alpha)
uniform float u_boundary_albedo[17];  // translucent, environment: its directional albedo at n.v = k / 16
#ifdef LUCENT_SHADOWS
uniform sampler2D u_light_depth;  // the depth map from the directional light, linear in [0, 1]
uniform mat4 u_light_vp;
uniform float u_light_range;      // far - near of its view, mesh units
uniform float u_shadow_eps;
#endif
uniform int u_display;       // 0: linear radiance out (offscreen); 1: display transform (a window)
uniform float u_exposure;    // 2^stops, with u_display
#ifdef LUCENT_TEXTURE
uniform sampler2D u_albedo;
#endif
#ifdef LUCENT_ENVIRONMENT
uniform vec3 u_sh[9];
uniform vec3 u_front_sh[9];  // the environment folded to the observer's side
uniform vec3 u_env_lights;   // the folded environment as Eq. 3's sum of lights
uniform sampler2DArray u_prefiltered;
uniform float u_level_alpha[8];
uniform int u_levels;
#endif
layout(location = 0) out vec4 o_color;
#ifdef LUCENT_GBUFFER
layout(location = 1) out vec4 o_normal;
layout(location = 2) out vec4 o_world;
layout(location = 3) out vec4 o_albedo;
#endif

const float kMinAlpha = 1e-4;
const float kMinCos = 1e-4;
const float kMaxRadiance = 1e6;
const float kPi = 3.14159265358979;

float phase_lobe(float g_in, float c_in) {
  float g = (isnan(g_in) || isinf(g_in)) ? 0.0 : clamp(g_in, -0.95, 0.95);
  float c = clamp(c_in, -1.0, 1.0);
  float denom = 1.0 + g * g - 2.0 * g * c;
  return (1.0 - g * g) / (denom * sqrt(denom));
}

// render/dielectric.h's twins: Fresnel from outside (index 1) onto u_ior, GGX, the lamp's reflection.
float fresnel_in(float cos_a, float eta) {
  cos_a = clamp(cos_a, 0.0, 1.0);
  float r = 1.0 / eta;
  float sin2_b = r * r * (1.0 - cos_a * cos_a);
  if (sin2_b >= 1.0) return 1.0;
  float cos_b = sqrt(1.0 - sin2_b);
  float rs = (cos_a - eta * cos_b) / (cos_a + eta * cos_b);
  float rp = (eta * cos_a - cos_b) / (eta * cos_a + cos_b);
  return clamp(0.5 * (rs * rs + rp * rp), 0.0, 1.0);
}
float ggx_lambda(float c, float a) {
  float c2 = c * c;
  if (c2 <= 0.0) return 1e12;
  return 0.5 * (-1.0 + sqrt(1.0 + a * a * max(0.0, 1.0 - c2) / c2));
}
float lamp_reflection(vec3 n, vec3 l, vec3 v, float eta, float alpha_in) {
  float ci = dot(n, l), co = dot(n, v);
  if (!(ci > 0.0) || !(co > 0.0)) return 0.0;
  vec3 hs = l + v;
  float hl = length(hs);
  if (!(hl > 1e-12)) return 0.0;
  vec3 h = hs / hl;
  float a = alpha_in;  // already dielectric::shading_alpha's, from the CPU
  float cm = dot(n, h);
  if (cm <= 0.0) return 0.0;
  float a2 = a * a, k = cm * cm * (a2 - 1.0) + 1.0;
  float dd = a2 / (kPi * k * k);
  float g2 = 1.0 / (1.0 + ggx_lambda(co, a) + ggx_lambda(ci, a));
  float r = kPi * fresnel_in(dot(v, h), eta) * dd * g2 / (4.0 * max(co, 1e-4));
  return (isnan(r) || isinf(r)) ? 0.0 : clamp(r, 0.0, 1e6);
}

float clamp_alpha(float a) { return (isnan(a) || isinf(a)) ? 1.0 : clamp(a, kMinAlpha, 1.0); }

float ward_specular(vec3 n, vec3 l, vec3 v, float alpha) {
  float ci = dot(n, l), co = dot(n, v);
  if (!(ci > 0.0) || !(co > 0.0)) return 0.0;
  vec3 hsum = l + v;
  float hlen = length(hsum);
  if (!(hlen > 1e-12)) return 0.0;
  float cd = clamp(dot(n, hsum / hlen), 1e-6, 1.0);
  float tan2 = (1.0 - cd * cd) / (cd * cd);
  float a = clamp_alpha(alpha);
  float lobe = exp(-tan2 / (a * a)) / (4.0 * a * a);
  float ratio = sqrt(max(ci, kMinCos) / max(co, kMinCos));
  return min(lobe * ratio, kMaxRadiance);
}

#ifdef LUCENT_ENVIRONMENT
vec3 sh_irradiance(vec3 sh[9], vec3 d) {
  float x = d.x, y = d.y, z = d.z;
  vec3 e = sh[0] * 0.282095
         + sh[1] * (0.488603 * y) + sh[2] * (0.488603 * z) + sh[3] * (0.488603 * x)
         + sh[4] * (1.092548 * x * y) + sh[5] * (1.092548 * y * z)
         + sh[6] * (0.315392 * (3.0 * z * z - 1.0)) + sh[7] * (1.092548 * x * z)
         + sh[8] * (0.546274 * (x * x - y * y));
  return max(e, vec3(0.0));
}
vec3 prefiltered(vec3 d, float alpha) {
  float u = 0.5 + atan(d.x, -d.z) / (2.0 * kPi);
  float v = acos(clamp(d.y, -1.0, 1.0)) / kPi;
  float a = clamp(alpha, u_level_alpha[0], u_level_alpha[u_levels - 1]);
  int i = 0;
  while (i + 2 < u_levels && a > u_level_alpha[i + 1]) ++i;
  float t = clamp((log(a) - log(u_level_alpha[i])) / (log(u_level_alpha[i + 1]) - log(u_level_alpha[i])), 0.0, 1.0);
  vec3 c0 = texture(u_prefiltered, vec3(u, v, float(i))).rgb;
  vec3 c1 = texture(u_prefiltered, vec3(u, v, float(i + 1))).rgb;
  return mix(c0, c1, t);
}
#endif

void main() {
  vec3 n = v_normal;
  // A mesh without normals: the face normal from screen-space derivatives.
  if (dot(n, n) < 1e-20) n = cross(dFdx(v_world), dFdy(v_world));
  // Scans have holes: faces seen from behind are shaded as seen from the front.
  if (!gl_FrontFacing) n = -n;
  vec3 to_eye = normalize(u_eye - v_world);
  vec3 albedo_tex = vec3(1.0);
#ifdef LUCENT_TEXTURE
  albedo_tex = texture(u_albedo, v_uv).rgb;
#endif
  vec3 albedo = u_base_color * albedo_tex;
  vec3 amb = u_ambient * u_rho_d * albedo;
  vec3 diff = vec3(0.0), spec = vec3(0.0), front = vec3(0.0), behind = vec3(0.0);
  float vis = 1.0, light_depth = 0.0, through_in = 1.0, through_out = 1.0;
#if defined(LUCENT_SHADOWS) && !defined(LUCENT_ENVIRONMENT)
  {  // How far the light travels through the object to this point: its depth behind the first surface.
    vec4 lc = u_light_vp * vec4(v_world, 1.0);
    vec3 ndc = lc.xyz / lc.w;
    float zx = ndc.z * 0.5 + 0.5;
    float zm = texture(u_light_depth, ndc.xy * 0.5 + 0.5).r;
    light_depth = max(zx - zm, 0.0) * u_light_range;
    float t = clamp((light_depth - u_shadow_eps) / max(u_shadow_eps, 1e-30), 0.0, 1.0);
    vis = 1.0 - t * t * (3.0 - 2.0 * t);
  }
#endif
  float len = length(n);
  vec3 nn = n;
  if (len > 1e-20 && !isinf(len) && !isnan(len)) {
    nn = n / len;
#ifdef LUCENT_ENVIRONMENT
    diff = u_rho_d * albedo * u_incident * sh_irradiance(u_sh, nn) * (1.0 / kPi);
#ifdef LUCENT_REVERSED
    front = u_rho_d * u_incident * sh_irradiance(u_front_sh, nn) * (1.0 / kPi);
#endif
#ifdef LUCENT_TRANSLUCENT
    behind = u_incident * sh_irradiance(u_sh, -nn) * (1.0 / kPi);
#endif
#ifdef LUCENT_SPECULAR
    if (dot(nn, to_eye) > 0.0) {
      vec3 r = 2.0 * dot(nn, to_eye) * nn - to_eye;
      float ks = u_rho_s, a = u_alpha;
#ifdef LUCENT_TRANSLUCENT
      {  // boundary_albedo_at
        float x = clamp(dot(nn, to_eye), 0.0, 1.0) * 16.0;
        int i = min(int(x), 15);
        ks = mix(u_boundary_albedo[i], u_boundary_albedo[i + 1], x - float(i));
      }
      a = u_roughness;
#endif
      spec = ks * u_incident * prefiltered(r, clamp_alpha(a));
    }
#endif
#else
    float ci = max(dot(nn, u_light_dir), 0.0);
    diff = u_rho_d * albedo * (u_incident * ci);
    front = vec3(u_rho_d * u_incident * max(dot(nn, u_front_light_dir), 0.0));
    behind = vec3(u_incident * max(-dot(nn, u_light_dir), 0.0));
#ifdef LUCENT_TRANSLUCENT
    if (u_back_weight > 0.0) {
      float f0 = fresnel_in(1.0, u_ior);  // at most 0.36 (index 4)
      through_out = 1.0 + u_back_weight * ((1.0 - fresnel_in(max(dot(nn, to_eye), 0.0), u_ior)) / (1.0 - f0) - 1.0);
      through_in = 1.0 + u_back_weight * ((1.0 - fresnel_in(ci, u_ior)) / (1.0 - f0) - 1.0);
    }
#endif
#ifdef LUCENT_SPECULAR
#ifdef LUCENT_TRANSLUCENT
    // The medium's rough dielectric reflects the lamp (ward.h, directional_terms).
    spec = vec3(u_incident * lamp_reflection(nn, u_light_dir, to_eye, u_ior, u_roughness));
#else
    spec = vec3(u_rho_s * u_incident * ward_specular(nn, u_light_dir, to_eye, u_alpha));
#endif
#endif
#endif
  }
  float ao = (isnan(v_occlusion) || isinf(v_occlusion)) ? 1.0 : clamp(v_occlusion, 0.0, 1.0);
#ifdef LUCENT_OCCLUSION
  amb *= ao;
#ifdef LUCENT_ENVIRONMENT
  diff *= ao;
#endif
#endif
  vec3 outc = vec3(0.0);
#ifdef LUCENT_AMBIENT
  outc += amb;
#endif
#ifdef LUCENT_TRANSLUCENT
  {
    // The front form (the light's own diffuse where it arrives) and the back form: the light that
    // enters elsewhere, through its path (or the thickness behind the point), concentrated towards
    // the lamp by the phase function (environment: averaged, 1).
    float raw = v_thickness;
#if !defined(LUCENT_ENVIRONMENT) && defined(LUCENT_SHADOWS)
    raw = light_depth;
    behind = vec3(u_back_share * u_rho_d * u_incident * (1.0 - vis));
#endif
    float d = (isnan(raw) || isinf(raw)) ? 0.0 : max(raw, 0.0);
    // transmitted_g: the lobe of light scattered max(1, sigma_s d) times.
    float gc = clamp(u_g, -0.95, 0.95);
    float nsc = max(1.0, u_sigma_s * d);
    float ge = 0.0;
    if (gc != 0.0) ge = gc * exp((nsc - 1.0) * log(abs(gc)));
    float p = phase_lobe(ge, dot(-u_light_dir, to_eye));
#ifdef LUCENT_ENVIRONMENT
    p = 1.0;
#endif
    // transmitted_fraction, vectorised: the diffusion slab exp(-s d) k / (1 - exp(-2 s (d + b))) with
    // k = 1 - exp(-2 s b) from the CPU, b / (d + b) where s b is tiny, Beer-Lambert where b is 0.
    vec3 sg = max(u_sigma_tr, vec3(0.0));
    vec3 bl = exp(-sg * d);
    vec3 slab = bl * u_slab_k / max(vec3(1.0) - exp(-2.0 * sg * (d + u_slab_b)), vec3(1e-30));
    vec3 lin = u_slab_b / max(vec3(d) + u_slab_b, vec3(1e-30));
    vec3 tau = mix(mix(slab, lin, vec3(lessThan(sg * u_slab_b, vec3(1e-4)))), bl, vec3(lessThanEqual(u_slab_b, vec3(0.0))));
    tau = clamp(tau, vec3(0.0), vec3(1.0));
    vec3 transmit = u_back_weight * p * tau;
    outc += through_out * (through_in * vis * diff + albedo * transmit * (1.0 - u_absorption) * behind);
  }
#else
#ifdef LUCENT_REVERSED
  vec3 lights = vec3(1.0);
#ifdef LUCENT_ENVIRONMENT
  lights = u_env_lights;
#endif
  outc += albedo * max((u_incident - u_absorption * u_incident) * lights - front, vec3(0.0));
#else
  outc += vis * diff;
#endif
#endif
#ifdef LUCENT_SPECULAR
  outc += vis * spec;
#endif
  for (int c = 0; c < 3; ++c) outc[c] = (isnan(outc[c]) || isinf(outc[c])) ? 0.0 : clamp(outc[c], 0.0, kMaxRadiance);
  if (u_display != 0) {  // the twin of display_transform(): exposure, clamp, sRGB
    for (int c = 0; c < 3; ++c) outc[c] = srgb_encode(outc[c] * u_exposure);
  }
  o_color = vec4(outc, 1.0);
#ifdef LUCENT_GBUFFER
  o_normal = vec4(n, light_depth);
  o_world = vec4(v_world, 1.0 + ao);  // alpha > 0 marks the object; 1 + its occlusion
  o_albedo = vec4(albedo_tex, v_thickness);
#endif
}
)";
}

std::string depth_vertex_source() {
  return R"(#version 330 core
layout(location = 0) in vec3 a_position;
uniform mat4 u_view_proj;
void main() { gl_Position = u_view_proj * vec4(a_position, 1.0); }
)";
}

std::string box_filter_vertex_source() {
  return R"(#version 330 core
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";
}

std::string box_filter_fragment_source() {
  return R"(#version 330 core
uniform sampler2D u_source;
uniform int u_n;
layout(location = 0) out vec4 o_color;
void main() {
  ivec2 base = ivec2(gl_FragCoord.xy) * u_n;
  vec4 sum = vec4(0.0);
  for (int j = 0; j < u_n; ++j)
    for (int i = 0; i < u_n; ++i) sum += texelFetch(u_source, base + ivec2(i, j), 0);
  o_color = sum / float(u_n * u_n);
}
)";
}

std::string depth_fragment_source() {
  return R"(#version 330 core
void main() {}
)";
}

}  // namespace lucent
