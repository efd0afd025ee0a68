// The translucency shader: the GPU (EGL/llvmpipe) against its C++ twin pixel by pixel, the
// variants, the paper's equations, and the hard cases that must stay finite.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>
#include <limits>

#include <glm/geometric.hpp>

#include "core/default_scene.h"
#include "bake/ao_integrator.h"
#include "raytrace/thickness.h"
#include "render/gl_context.h"
#include "test_support.h"
#include "render/stimulus_renderer.h"

namespace lucent {
namespace {

using ward::Material;
using ward::Mode;

// GPU float math (llvmpipe's exp, log, pow, atan) against libm, and bilinear weights with 8
// fractional bits in llvmpipe's sampler: 2e-3 relative plus 2e-3 absolute per channel.
constexpr float kAbs = 2e-3f, kRel = 2e-3f;

class Shader : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto ctx = create_offscreen_context();
    ASSERT_TRUE(ctx.ok()) << ctx.error().message;
    ctx_ = std::move(ctx).value().release();
    renderer_ = new StimulusRenderer();
    scene_mesh_ = new Mesh(make_default_scene({.subdivisions = 4}));
    auto rs = raytrace::RayScene::build(*scene_mesh_);
    ASSERT_TRUE(rs.ok());
    thickness_ = new std::vector<float>(raytrace::vertex_thickness(**rs, *scene_mesh_, {.samples = 16}));
    bake::AoOptions ao;
    ao.samples = 32;
    auto occ = bake::ambient_occlusion(**rs, scene_mesh_->positions, scene_mesh_->normals, ao);
    ASSERT_TRUE(occ.ok());
    occlusion_ = new std::vector<float>(std::move(occ).value());
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete scene_mesh_;
    delete thickness_;
    delete occlusion_;
    delete ctx_;
  }

  static StimulusScene scene(Mode mode, LightingPreset preset) {
    StimulusScene s;
    s.mesh = scene_mesh_;
    s.material.mode = mode;
    s.material.rho_d = 0.7f;
    s.material.rho_s = 0.2f;
    s.material.alpha = 0.15f;
    s.material.base_color = {0.9f, 0.85f, 0.7f};
    s.lighting.preset = preset;
    s.lighting.direction = {-0.5f, 0.6f, 0.3f};
    s.camera = frame_bounds(compute_bounds(*scene_mesh_), 4.0f / 3.0f);
    s.background = {0.05f, 0.05f, 0.05f};
    s.thickness = thickness_;
    s.occlusion = occlusion_;
    // Per unit: the fins pass light, the body hardly; the lobe fades after 1 / 1.5 units.
    // The diffusion slab's extrapolation distance: 0.3, 0.2, 0.1 units.
    // The boundary: index 1.4, GGX roughness 0.15 (its reflection of the lamp and its Fresnel);
    // the back form sends 0.7 of the lit face's diffuse through.
    s.translucency = {glm::vec3(2.0f, 3.0f, 4.5f), 0.6f, 1.5f, glm::vec3(0.3f, 0.2f, 0.1f), {1.4f, 0.15f}, 0.7f};
    return s;
  }

  // Compares GPU and twin on every pixel; returns the number of object pixels.
  static int compare(const StimulusScene& s, RenderSize size = {96, 72}) {
    Result<RenderOutput> out = renderer_->render(s, size, true);
    EXPECT_TRUE(out.ok()) << out.error().message;
    if (!out.ok()) return 0;
    const Image twin = shade_gbuffer(*out, s);
    int object = 0, bad = 0;
    for (int y = 0; y < size.height; ++y)
      for (int x = 0; x < size.width; ++x) {
        if (out->color.at(x, y, 3) > 0.0f) ++object;
        EXPECT_EQ(out->color.at(x, y, 3) > 0.0f, out->world.at(x, y, 3) > 0.0f);
        for (int c = 0; c < 3; ++c) {
          const float g = out->color.at(x, y, c), t = twin.at(x, y, c);
          if (!(std::abs(g - t) <= kAbs + kRel * std::abs(t))) {
            if (++bad <= 5) ADD_FAILURE() << out->effects.name() << " pixel " << x << "," << y << " channel " << c
                                         << ": GPU " << g << " twin " << t;
          }
        }
      }
    EXPECT_EQ(bad, 0) << out->effects.name();
    return object;
  }

  static GlContext* ctx_;
  static StimulusRenderer* renderer_;
  static Mesh* scene_mesh_;
  static std::vector<float>* thickness_;
  static std::vector<float>* occlusion_;
};
GlContext* Shader::ctx_ = nullptr;
StimulusRenderer* Shader::renderer_ = nullptr;
Mesh* Shader::scene_mesh_ = nullptr;
std::vector<float>* Shader::thickness_ = nullptr;
std::vector<float>* Shader::occlusion_ = nullptr;

TEST_F(Shader, GpuMatchesTwinInBothModesAndAllPresets) {
  for (Mode mode : {Mode::Opaque, Mode::Reversed, Mode::Translucent})
    for (LightingPreset p : {LightingPreset::Diffused, LightingPreset::Top, LightingPreset::Front, LightingPreset::Back,
                             LightingPreset::Directional}) {
      SCOPED_TRACE(std::string(ward::mode_name(mode)) + " " + preset_name(p));
      EXPECT_GT(compare(scene(mode, p)), 96 * 72 / 10);  // the object fills a good part of the frame
    }
}

TEST_F(Shader, GpuMatchesTwinWithALampAboveOneAndAbsorption) {
  // L_i != 1 and a != 0 reach the GLSL's every use of them (diffuse, specular, Eq. 3's reversed
  // term, the translucent back form), so a shader that drops either differs from the twin.
  for (Mode mode : {Mode::Opaque, Mode::Reversed, Mode::Translucent})
    for (LightingPreset p : {LightingPreset::Diffused, LightingPreset::Back, LightingPreset::Directional}) {
      SCOPED_TRACE(std::string(ward::mode_name(mode)) + " " + preset_name(p));
      StimulusScene s = scene(mode, p);
      s.material.incident = 1.6f;
      s.material.absorption = 0.15f;
      EXPECT_GT(compare(s), 96 * 72 / 10);
    }
}

TEST_F(Shader, GpuMatchesTwinWithATexture) {
  // A checker texture through the default scene's absent UVs gives a constant lookup; use a
  // quad with UVs instead so that the texture varies over the image.
  Mesh quad;
  quad.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  quad.normals.assign(4, glm::vec3(0, 0, 1));
  quad.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  quad.indices = {0, 1, 2, 0, 2, 3};
  Image tex(8, 8, 3);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x)
      for (int c = 0; c < 3; ++c) tex.at(x, y, c) = ((x + y) % 2) ? 0.9f : 0.3f;
  for (Mode mode : {Mode::Opaque, Mode::Reversed}) {
    StimulusScene s = scene(mode, LightingPreset::Directional);
    s.mesh = &quad;
    s.texture = &tex;
    s.lighting.direction = {0.2f, 0.3f, 1.0f};
    s.camera.eye = {0, 0, 4};
    s.camera.target = {0, 0, 0};
    s.camera.near_plane = 0.5f;
    s.camera.far_plane = 10.0f;
    EXPECT_GT(compare(s), 1000);
  }
}

TEST_F(Shader, EveryVariantCompiles) {
  for (uint32_t bits = 0; bits < Effects::kVariantCount; ++bits) {
    Status s = renderer_->prepare(Effects{bits});
    EXPECT_TRUE(s.ok()) << Effects{bits}.name() << ": " << (s.ok() ? "" : s.error().message);
    s = renderer_->prepare(Effects{bits | Effects::GBuffer});
    EXPECT_TRUE(s.ok()) << Effects{bits}.name();
  }
  EXPECT_GE(renderer_->cached_programs(), 2u * Effects::kVariantCount);
}

TEST_F(Shader, DisabledEffectsContributeNothing) {
  // Rendering with an effect compiled in but its parameter at zero equals the variant without it.
  StimulusScene s = scene(Mode::Opaque, LightingPreset::Top);
  s.material.rho_s = 0.0f;
  s.material.ambient = 0.0f;
  const Effects without = effects_for(s.material, s.lighting, false);
  ASSERT_FALSE(without.has(Effects::Specular));
  ASSERT_FALSE(without.has(Effects::Ambient));
  Result<RenderOutput> a = renderer_->render(s, {64, 48});
  ASSERT_TRUE(a.ok());
  for (Effects::Bit bit : {Effects::Specular, Effects::Ambient}) {
    StimulusScene forced = s;
    forced.effects_override = without.with(bit);
    Result<RenderOutput> b = renderer_->render(forced, {64, 48});
    ASSERT_TRUE(b.ok());
    EXPECT_EQ(a->color.pixels, b->color.pixels) << Effects{bit}.name();
  }
  // And each enabled term does add something where it can: specular on a lit, glossy object.
  StimulusScene glossy = s;
  glossy.material.rho_s = 0.5f;
  Result<RenderOutput> c = renderer_->render(glossy, {64, 48});
  ASSERT_TRUE(c.ok());
  EXPECT_NE(a->color.pixels, c->color.pixels);
}

TEST_F(Shader, BackLightIsDarkWhenOpaqueAndBrightWhenReversed) {
  // The paper's point (Fig. 1, Eq. 4): under back lighting the visible side gets no direct light,
  // so the opaque object is dark, and reversing the diffuse term makes it glow.
  auto mean = [&](Mode mode) {
    StimulusScene s = scene(mode, LightingPreset::Back);
    s.material.rho_s = 0.0f;
    Result<RenderOutput> out = renderer_->render(s, {64, 48});
    EXPECT_TRUE(out.ok());
    double sum = 0;
    int n = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 64; ++x)
        if (out->color.at(x, y, 3) > 0) {
          sum += out->color.at(x, y, 1);
          ++n;
        }
    return sum / std::max(n, 1);
  };
  const double opaque = mean(Mode::Opaque), reversed = mean(Mode::Reversed);
  EXPECT_LT(opaque, 0.15);
  EXPECT_GT(reversed, 0.35);
  EXPECT_GT(reversed, 3 * opaque);
}

TEST_F(Shader, ReversedBackLightIsEquation3OfTheMirroredFrontLight) {
  // Eq. 3 as derived: I_back = L_i - a L_i - I_front, with I_front the diffuse term under the light
  // on the observer's side (Fig. 2a). The back booth's lamp mirrored through the plane facing the
  // viewer lights an opaque render from the front; the reversed back-lit render equals L_i - a L_i
  // minus it, pixel by pixel, and it is shaded (not a constant).
  StimulusScene back = scene(Mode::Reversed, LightingPreset::Back);
  back.material.rho_s = 0.0f;
  back.material.ambient = 0.0f;
  back.material.base_color = glm::vec3(1.0f);
  back.material.incident = 1.3f;
  back.material.absorption = 0.2f;  // L_i - a L_i = 1.04 > rho_d: nothing clamps
  StimulusScene front = back;
  front.material.mode = Mode::Opaque;
  front.lighting.preset = LightingPreset::Directional;
  front.lighting.direction = observer_side(light_direction(back.lighting, back.camera), view_axis(back.camera));
  front.lighting.shadows = false;  // Eq. 3's I_front is the diffuse term itself, unshadowed
  ASSERT_GT(glm::dot(front.lighting.direction, view_axis(back.camera)), 0.4f);  // now in front
  const RenderSize size{80, 60};
  Result<RenderOutput> rb = renderer_->render(back, size), rf = renderer_->render(front, size);
  ASSERT_TRUE(rb.ok() && rf.ok());
  const float li = 1.3f * (1.0f - 0.2f);
  double sum = 0, sum2 = 0;
  int n = 0, bad = 0;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      if (rb->color.at(x, y, 3) <= 0.0f) continue;
      const float expect = li - rf->color.at(x, y, 0), got = rb->color.at(x, y, 0);
      if (!(std::abs(got - expect) <= kAbs + kRel * expect) && ++bad <= 5)
        ADD_FAILURE() << "pixel " << x << "," << y << ": reversed " << got << ", L_i - a L_i - front-lit " << expect;
      sum += got;
      sum2 += double(got) * got;
      ++n;
    }
  ASSERT_GT(n, size.width * size.height / 10);
  EXPECT_EQ(bad, 0);
  const double sd = std::sqrt(std::max(0.0, sum2 / n - (sum / n) * (sum / n)));
  EXPECT_GT(sd, 0.05) << "the back-lit reversed image is flat";
}

// Hue in degrees (HSV) of a linear RGB colour; -1 when it has no chroma to speak of.
double hue_deg(const glm::vec3& c) {
  const float mx = std::max({c.r, c.g, c.b}), mn = std::min({c.r, c.g, c.b});
  const float d = mx - mn;
  if (!(d > 0.02f * std::max(mx, 1e-6f)) || mx <= 0.0f) return -1;
  double h;
  if (mx == c.r) h = 60.0 * std::fmod((c.g - c.b) / d, 6.0);
  else if (mx == c.g) h = 60.0 * ((c.b - c.r) / d + 2.0);
  else h = 60.0 * ((c.r - c.g) / d + 4.0);
  return h < 0 ? h + 360 : h;
}
double hue_distance(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

TEST_F(Shader, ReversedModeKeepsTheMaterialsColourUnderEveryBooth) {
  // The transmitted light carries the medium's colour: a green and a red material stay green and
  // red (hue within 12 degrees of the base colour's in 95 % of the object's pixels, the mean
  // colour's within 6) under each booth, highlights and all.
  for (const glm::vec3 base : {glm::vec3(0.25f, 0.7f, 0.3f), glm::vec3(0.8f, 0.15f, 0.1f)})
    for (LightingPreset p : {LightingPreset::Diffused, LightingPreset::Top, LightingPreset::Front, LightingPreset::Back}) {
      SCOPED_TRACE(std::string(preset_name(p)) + (base.g > base.r ? " green" : " red"));
      StimulusScene s = scene(Mode::Reversed, p);
      s.material.base_color = base;
      Result<RenderOutput> out = renderer_->render(s, {64, 48});
      ASSERT_TRUE(out.ok());
      const double want = hue_deg(base);
      std::vector<double> off;
      glm::dvec3 mean(0.0);
      for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) {
          if (out->color.at(x, y, 3) <= 0.0f) continue;
          const glm::vec3 c(out->color.at(x, y, 0), out->color.at(x, y, 1), out->color.at(x, y, 2));
          mean += glm::dvec3(c);
          const double h = hue_deg(c);
          if (h >= 0) off.push_back(hue_distance(h, want));
        }
      ASSERT_GT(off.size(), 200u);
      std::sort(off.begin(), off.end());
      EXPECT_LT(off[off.size() * 95 / 100], 12.0);
      EXPECT_LT(hue_distance(hue_deg(glm::vec3(mean)), want), 6.0);
    }
}

TEST_F(Shader, TranslucentThinPartsLightUpWhenBackLitAndThickPartsDoNot) {
  // A slab 0.2 thick and a block 4 thick side by side, lit from straight behind: in the
  // translucent mode the light comes through each along its own path, exp(-sigma_tr d), so the
  // slab's face is far brighter than the block's; opaque, both faces are in shadow alike.
  Mesh two = test::box({-2.2f, -1, -0.1f}, {-0.2f, 1, 0.1f});
  const Mesh block = test::box({0.2f, -1, -2.0f}, {2.2f, 1, 2.0f});
  const uint32_t base = uint32_t(two.positions.size());
  two.positions.insert(two.positions.end(), block.positions.begin(), block.positions.end());
  two.normals.insert(two.normals.end(), block.normals.begin(), block.normals.end());
  for (uint32_t i : block.indices) two.indices.push_back(base + i);
  two.submeshes = {{"two", 0, uint32_t(two.indices.size())}};
  auto face_means = [&](Mode mode) {
    StimulusScene s = scene(mode, LightingPreset::Directional);
    s.mesh = &two;
    s.thickness = nullptr;
    s.material.rho_s = 0.0f;
    s.material.ambient = 0.0f;
    s.material.base_color = glm::vec3(1.0f);
    s.camera = Camera{};
    s.camera.eye = {0, 0, 12};
    s.camera.target = {0, 0, 0};
    s.camera.near_plane = 1.0f;
    s.camera.far_plane = 30.0f;
    s.lighting.direction = {0, 0, -1};  // towards the light: behind the objects
    s.translucency = {glm::vec3(0.8f), 0.0f, 0.0f, glm::vec3(0.0f), {}};
    Result<RenderOutput> out = renderer_->render(s, {96, 48});
    EXPECT_TRUE(out.ok());
    double sum[2] = {0, 0};
    int n[2] = {0, 0};
    for (int y = 18; y < 30; ++y)
      for (int x = 0; x < 96; ++x)
        if (out->color.at(x, y, 3) > 0.0f) {
          const int k = x < 48 ? 0 : 1;
          sum[k] += out->color.at(x, y, 1);
          ++n[k];
        }
    EXPECT_GT(n[0], 50);
    EXPECT_GT(n[1], 50);
    return std::pair<double, double>(sum[0] / std::max(n[0], 1), sum[1] / std::max(n[1], 1));
  };
  const auto [thin, thick] = face_means(Mode::Translucent);
  // exp(-0.8 * 0.2) = 0.85 against exp(-0.8 * 4) = 0.04, times half the diffuse (0.35).
  EXPECT_NEAR(thin, 0.5 * 0.7 * std::exp(-0.8 * 0.2), 0.03);
  EXPECT_LT(thick, 0.05);
  const auto [thin_o, thick_o] = face_means(Mode::Opaque);
  EXPECT_LT(thin_o, 0.01);
  EXPECT_LT(thick_o, 0.01);
}

TEST_F(Shader, OcclusionDarkensTheCrevicesUnderTheDiffusedBoothAndNothingOnASphere) {
  // Under the environment the ambient and diffuse terms are multiplied by the AO of Eq. 1: on the
  // default scene's crevices the render darkens (its mean by at least 3 %, no pixel brightens), and
  // on a sphere, which occludes nothing of itself (AO 1 everywhere), it is the same image. The
  // opaque and the translucent mode both (the reversed mode is the paper's and has none).
  auto mean_and = [&](StimulusScene s, bool occlusion, Image* out_img) {
    s.lighting.occlusion = occlusion;
    s.material.rho_s = 0.0f;
    Result<RenderOutput> out = renderer_->render(s, {80, 60});
    EXPECT_TRUE(out.ok());
    EXPECT_EQ(out->effects.has(Effects::Occlusion), occlusion);
    if (out_img) *out_img = out->color;
    double sum = 0;
    int n = 0;
    for (int y = 0; y < 60; ++y)
      for (int x = 0; x < 80; ++x)
        if (out->color.at(x, y, 3) > 0) sum += out->color.at(x, y, 1), ++n;
    return sum / std::max(n, 1);
  };
  for (const Mode mode : {Mode::Opaque, Mode::Translucent}) {
    StimulusScene s = scene(mode, LightingPreset::Diffused);
    Image with, without;
    const double m_with = mean_and(s, true, &with), m_without = mean_and(s, false, &without);
    EXPECT_LT(m_with, 0.97 * m_without) << ward::mode_name(mode);
    for (size_t i = 0; i < with.pixels.size(); ++i) EXPECT_LE(with.pixels[i], without.pixels[i] + 1e-4f);
  }
  StimulusScene s = scene(Mode::Opaque, LightingPreset::Diffused);
  const Mesh sphere = test::icosphere(1.0f, 3);
  auto rs = raytrace::RayScene::build(sphere);
  ASSERT_TRUE(rs.ok());
  bake::AoOptions ao;
  ao.samples = 64;
  auto occ = bake::ambient_occlusion(**rs, sphere.positions, sphere.normals, ao);
  ASSERT_TRUE(occ.ok());
  for (float v : *occ) EXPECT_NEAR(v, 1.0f, 1e-6f);
  StimulusScene ss = s;
  ss.mesh = &sphere;
  ss.thickness = nullptr;
  ss.occlusion = &*occ;
  ss.camera = frame_bounds(compute_bounds(sphere), 4.0f / 3.0f);
  Image a, b;
  mean_and(ss, true, &a);
  mean_and(ss, false, &b);
  ASSERT_EQ(a.pixels.size(), b.pixels.size());
  for (size_t i = 0; i < a.pixels.size(); ++i) EXPECT_NEAR(a.pixels[i], b.pixels[i], 1e-5f);
}

TEST_F(Shader, HardCasesStayFiniteOnTheGpu) {
  // Grazing view all around the silhouette, alpha at its floor, rho at 0 and 1, zero-length
  // normals (a mesh whose normals are all zero), and faces seen from behind.
  Mesh zero = *scene_mesh_;
  zero.normals.assign(zero.positions.size(), glm::vec3(0.0f));
  for (const Mesh* mesh : {static_cast<const Mesh*>(scene_mesh_), static_cast<const Mesh*>(&zero)})
    for (float alpha : {1e-4f, 1e-3f, 1.0f})
      for (float rho : {0.0f, 1.0f})
        for (Mode mode : {Mode::Opaque, Mode::Reversed}) {
          StimulusScene s = scene(mode, LightingPreset::Front);
          s.mesh = mesh;
          s.material.alpha = alpha;
          s.material.rho_s = rho;
          s.material.rho_d = rho;
          s.material.absorption = 1.0f;
          Result<RenderOutput> out = renderer_->render(s, {48, 36});
          ASSERT_TRUE(out.ok());
          for (float v : out->color.pixels) {
            ASSERT_TRUE(std::isfinite(v)) << "alpha " << alpha << " rho " << rho;
            ASSERT_GE(v, 0.0f);
            ASSERT_LE(v, ward::kMaxRadiance);
          }
        }
}

// render()'s samples per pixel: n x n at the centres of the pixel's n x n cells, averaged, which is
// the image drawn at n times the size and box-filtered (the path tracer's box filter); the
// per-sample passes used past the supersampling limit give the same image; a silhouette pixel's
// alpha is the share of its samples on the object; a count that is not a square is refused.
TEST_F(Shader, PixelSamplesAverageTheImageDrawnAtNTimesItsSize) {
  StimulusScene s = scene(Mode::Translucent, LightingPreset::Back);
  const int w = 40, h = 30, n = 4;
  s.pixel_samples = 1;
  Result<RenderOutput> large = renderer_->render(s, {w * n, h * n});
  Result<RenderOutput> centres = renderer_->render(s, {w, h});
  s.pixel_samples = n * n;
  Result<RenderOutput> one_pass = renderer_->render(s, {w, h});
  renderer_->set_supersample_limit(0);
  Result<RenderOutput> passes = renderer_->render(s, {w, h});
  renderer_->set_supersample_limit(size_t(1) << 26);
  ASSERT_TRUE(large.ok() && centres.ok() && one_pass.ok() && passes.ok());
  int partial = 0, off_grid = 0, differ = 0, centre_partial = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 4; ++c) {
        double box = 0.0;
        for (int j = 0; j < n; ++j)
          for (int i = 0; i < n; ++i) box += large->color.at(x * n + i, y * n + j, c);
        box /= n * n;
        const float a = one_pass->color.at(x, y, c), b = passes->color.at(x, y, c);
        EXPECT_NEAR(a, box, 1e-5 + 1e-5 * std::abs(box)) << x << "," << y << " channel " << c;
        differ += std::abs(a - b) > kAbs + kRel * std::abs(a);
        if (c == 3) {
          partial += a > 0.0f && a < 1.0f;
          off_grid += std::abs(a * 16.0f - std::round(a * 16.0f)) > 1e-4f;
          const float ca = centres->color.at(x, y, 3);
          centre_partial += ca > 0.0f && ca < 1.0f;
        }
      }
  EXPECT_GT(partial, 20);         // the silhouette, partly covered
  EXPECT_EQ(off_grid, 0);         // in sixteenths
  EXPECT_EQ(centre_partial, 0);   // one sample: on the object or not
  EXPECT_LE(differ, w * h * 4 / 100) << "the per-sample passes against the one large image";
  s.pixel_samples = 12;
  Result<RenderOutput> refused = renderer_->render(s, {w, h});
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("is not a square number"), std::string::npos) << refused.error().message;
}

TEST(Thickness, ASpheresIsFourThirdsOfItsRadius) {
  // From a point of a sphere of radius r the chord at angle theta to the inward normal is
  // 2 r cos(theta); its cosine-weighted mean over the hemisphere is 2 r (1/3) / (1/2) = 4 r / 3.
  const Mesh sphere = test::icosphere(2.0f, 4);
  auto rs = raytrace::RayScene::build(sphere);
  ASSERT_TRUE(rs.ok());
  const std::vector<float> t = raytrace::vertex_thickness(**rs, sphere, {.samples = 256});
  ASSERT_EQ(t.size(), sphere.positions.size());
  double mean = 0;
  for (float x : t) {
    ASSERT_TRUE(std::isfinite(x));
    EXPECT_NEAR(x, 8.0 / 3.0, 0.08);  // each vertex: 256 stratified directions
    mean += x;
  }
  EXPECT_NEAR(mean / double(t.size()), 8.0 / 3.0, 0.01);
  // The same whatever the thread count.
  EXPECT_EQ(t, raytrace::vertex_thickness(**rs, sphere, {.samples = 256, .threads = 1}));
  // The default scene's fins are thinner than its body: their thickness is at most a third of
  // the body's median.
  const Mesh scene = make_default_scene();
  auto rs2 = raytrace::RayScene::build(scene);
  ASSERT_TRUE(rs2.ok());
  std::vector<float> d = raytrace::vertex_thickness(**rs2, scene, {.samples = 16});
  std::sort(d.begin(), d.end());
  EXPECT_LT(d[d.size() / 20], d[d.size() / 2] / 3.0f) << "5th percentile against the median";
}

// The lobe of light scattered n = max(1, sigma_s d) times: mean cosine g^n (the n-fold
// convolution of Henyey-Greenstein), the sign of g kept; no scattering coefficient, no fading.
TEST(ShaderTwin, TheForwardLobeFadesWithTheScatteringAlongThePath) {
  EXPECT_FLOAT_EQ(transmitted_g(0.8f, 0.0f, 5.0f), 0.8f);
  EXPECT_FLOAT_EQ(transmitted_g(0.8f, 2.0f, 0.1f), 0.8f);  // under one event: the medium's own g
  EXPECT_NEAR(transmitted_g(0.8f, 2.0f, 5.0f), std::pow(0.8, 10.0), 1e-6);
  EXPECT_NEAR(transmitted_g(-0.5f, 1.0f, 3.0f), -0.125, 1e-6);
  EXPECT_EQ(transmitted_g(0.0f, 3.0f, 2.0f), 0.0f);
  EXPECT_EQ(transmitted_g(0.8f, 1e30f, 1e30f), 0.0f);  // thick beyond measure: isotropic, finite
  EXPECT_FLOAT_EQ(transmitted_g(0.99f, 0.0f, 0.0f), 0.95f);  // clamped as phase_lobe clamps it
  // The lobe towards the lamp shrinks towards isotropic (1) as the path lengthens.
  const float near = phase_lobe(transmitted_g(0.8f, 2.0f, 0.5f), 1.0f), mid = phase_lobe(transmitted_g(0.8f, 2.0f, 4.0f), 1.0f),
              far = phase_lobe(transmitted_g(0.8f, 2.0f, 20.0f), 1.0f);
  EXPECT_NEAR(near, 45.0f, 0.01f);  // HG(0.8) straight ahead: (1 - g^2) / (1 - g)^3
  EXPECT_GT(near, mid);
  EXPECT_GT(mid, far);
  EXPECT_NEAR(far, 1.0f, 0.01f);  // 40 events: isotropic
}

// The diffusion slab's transmittance relative to the lit face: sinh(s b) / sinh(s (d + b)),
// b / (d + b) without absorption, Beer-Lambert without an extrapolation distance; finite always.
TEST(ShaderTwin, TheDiffusionSlabTransmitsAsItsClosedFormSays) {
  const glm::vec3 s(0.1f, 0.5f, 2.0f), b(2.0f, 1.0f, 0.5f);
  for (float d : {0.0f, 0.3f, 2.0f, 10.0f}) {
    const glm::vec3 t = transmitted_fraction(s, b, d);
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(t[c], std::sinh(double(s[c]) * b[c]) / std::sinh(double(s[c]) * (d + b[c])), 1e-5) << d << " " << c;
    const glm::vec3 bl = transmitted_fraction(s, glm::vec3(0.0f), d);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(bl[c], std::exp(-double(s[c]) * d), 1e-6);
  }
  EXPECT_NEAR(transmitted_fraction(glm::vec3(0.0f), b, 3.0f).x, 2.0 / 5.0, 1e-6);  // no absorption: b / (d + b)
  // Deep inside: exp(-s d) (1 - exp(-2 s b)).
  EXPECT_NEAR(transmitted_fraction(s, b, 40.0f).y / std::exp(-0.5 * 40.0), 1.0 - std::exp(-2.0 * 0.5 * 1.0), 1e-4);
  for (const glm::vec3 t : {transmitted_fraction(glm::vec3(1e4f), glm::vec3(1e-4f), 1e4f),
                            transmitted_fraction(glm::vec3(NAN), glm::vec3(INFINITY), 1.0f),
                            transmitted_fraction(glm::vec3(1.0f), glm::vec3(1.0f), 1e30f)})
    for (int c = 0; c < 3; ++c) {
      EXPECT_TRUE(std::isfinite(t[c]));
      EXPECT_GE(t[c], 0.0f);
      EXPECT_LE(t[c], 1.0f);
    }
}

// The translucent mode's boundary is the medium's rough dielectric: with no diffuse (rho_d = 0),
// what a lamp gives a point is its microfacet reflection, test::microfacet_lamp_reflection, for
// lamps in front, beside and behind and views to 80 degrees; rho_s = 0 turns it off; a smooth
// boundary (roughness 0) is drawn as dielectric::kSmoothAlpha; the Fresnel loss on the light's
// way in and out is nothing at normal incidence and all at grazing.
TEST(ShaderTwin, TheTranslucentBoundaryReflectsALampAsTheMicrofacetModelSays) {
  const float pi = 3.14159265f;
  int tested = 0;
  for (const float ior : {1.33f, 1.5f, 2.4f})
    for (const float alpha : {0.05f, 0.2f, 0.6f})
      for (const glm::vec3 lamp : {glm::vec3(0.3f, 0.4f, 1.0f), glm::vec3(1.0f, 0.3f, 0.2f), glm::vec3(-0.45f, 0.5f, -0.75f)})
        for (int i = 0; i < 12; ++i) {
          const float theta = (5.0f + 75.0f * float(i) / 11.0f) * pi / 180.0f, phi = float(i) * 2.399963f;
          const glm::vec3 n(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
          const glm::vec3 l = glm::normalize(lamp), v(0, 0, 1);
          Material m;
          m.mode = Mode::Translucent;
          m.rho_d = 0.0f;
          m.ambient = 0.0f;
          ShadingContext ctx;
          ctx.effects = Effects{Effects::Translucent | Effects::Specular};
          ctx.light_dir = l;
          ctx.front_light_dir = observer_side(l, v);
          ctx.back_weight = 0.0f;  // the back form's light from the far side is another term
          ctx.medium.boundary = {ior, alpha};
          const float got = shade({n, v, glm::vec3(1.0f), 0.0f}, m, ctx).g;
          const double want = test::microfacet_lamp_reflection(n, l, v, ior, alpha);
          EXPECT_NEAR(got, want, 1e-4 + 1e-4 * want) << ior << " " << alpha << " theta " << theta;
          m.rho_s = 0.0f;
          ctx.effects = Effects{Effects::Translucent};
          EXPECT_EQ(shade({n, v, glm::vec3(1.0f), 0.0f}, m, ctx).g, 0.0f);
          ++tested;
        }
  EXPECT_EQ(tested, 3 * 3 * 3 * 12);
  // Smooth: the highlight of dielectric::kSmoothAlpha, finite and bright at the mirror direction.
  Material tm;
  tm.mode = Mode::Translucent;
  const glm::vec3 l = glm::normalize(glm::vec3(0.3f, 0.0f, 1.0f)), v(0, 0, 1), n = glm::normalize(l + v);
  const ward::Terms smooth = ward::directional_terms({n, v}, tm, l, l, 0.0f, {1.5f, 0.0f});
  const double sharp = test::microfacet_lamp_reflection(n, l, v, 1.5, dielectric::kSmoothAlpha);
  EXPECT_NEAR(smooth.specular.g, sharp, 1e-3 * sharp);
  EXPECT_GT(smooth.specular.g, 10.0 * test::microfacet_lamp_reflection(n, l, v, 1.5, 0.2));
  // The way in and out: (1 - F) / (1 - F0), 1 at normal incidence, 0 at grazing, with the back form.
  const ward::Terms face = ward::directional_terms({{0, 0, 1}, {0, 0, 1}}, tm, {0, 0, 1}, {0, 0, 1}, 1.0f, {1.5f, 0.2f});
  EXPECT_NEAR(face.through_in, 1.0f, 1e-6f);
  EXPECT_NEAR(face.through_out, 1.0f, 1e-6f);
  const ward::Terms edge = ward::directional_terms({{0, 0, 1}, {1, 0, 0}}, tm, {0, 0, 1}, {0, 0, 1}, 1.0f, {1.5f, 0.2f});
  EXPECT_NEAR(edge.through_out, 0.0f, 1e-6f);
}

// The boundary's directional albedo (the environment's reflection in the translucent mode):
// against a brute-force integral of the written-out microfacet model over the hemisphere,
// (1 / pi) times the integral of test::microfacet_lamp_reflection; F0 seen face-on when nearly
// smooth; below Fresnel's reflectance at grazing; its table interpolated linearly.
TEST(ShaderTwin, TheBoundarysAlbedoIsItsReflectionIntegratedOverTheHemisphere) {
  const double pi = 3.14159265358979323846;
  for (const double alpha : {0.1, 0.3, 0.6})
    for (const double co : {0.15, 0.5, 0.9}) {
      const glm::dvec3 n(0, 0, 1), v(std::sqrt(1.0 - co * co), 0.0, co);
      const int nt = 600, np = 600;
      double sum = 0.0;
      for (int i = 0; i < nt; ++i) {
        const double th = (i + 0.5) / nt * pi / 2;
        for (int j = 0; j < np; ++j) {
          const double ph = (j + 0.5) / np * 2 * pi;
          const glm::dvec3 l(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
          sum += test::microfacet_lamp_reflection(n, l, v, 1.5, alpha) * std::sin(th) * (pi / 2 / nt) * (2 * pi / np);
        }
      }
      const double want = sum / pi;
      EXPECT_NEAR(dielectric::reflection_albedo(float(co), 1.5f, float(alpha)), want, 0.02 * want + 1e-4)
          << "alpha " << alpha << " cos " << co;
    }
  EXPECT_NEAR(dielectric::reflection_albedo(1.0f, 1.5f, 0.02f), 0.04f, 0.002f);
  EXPECT_LT(dielectric::reflection_albedo(0.05f, 1.5f, 0.3f), dielectric::fresnel(0.05f, 1.0f, 1.5f));
  const std::array<float, kAlbedoTable> t = boundary_albedo_table({1.5f, 0.3f});
  EXPECT_FLOAT_EQ(boundary_albedo_at(t, 0.5f), t[8]);
  EXPECT_NEAR(boundary_albedo_at(t, 0.5f + 0.5f / 16.0f), 0.5f * (t[8] + t[9]), 1e-6f);
  for (float c : {-1.0f, 0.0f, 1.0f, 2.0f, std::numeric_limits<float>::quiet_NaN()})
    EXPECT_TRUE(std::isfinite(boundary_albedo_at(t, c)));
}

TEST(ShaderTwin, WardMatchesEquation5) {
  // f = rho_s / (4 pi a^2 sqrt(ci co)) exp(-tan^2 d / a^2); the twin returns pi * ci * f / rho_s.
  const glm::vec3 n(0, 0, 1);
  const glm::vec3 l = glm::normalize(glm::vec3(0.3f, 0.1f, 1.0f)), v = glm::normalize(glm::vec3(-0.2f, 0.2f, 1.0f));
  const float a = 0.2f;
  const glm::vec3 h = glm::normalize(l + v);
  const float ci = glm::dot(n, l), co = glm::dot(n, v), cd = glm::dot(n, h);
  const float tan2 = (1 - cd * cd) / (cd * cd);
  const float f = 1.0f / (4 * 3.14159265f * a * a * std::sqrt(ci * co)) * std::exp(-tan2 / (a * a));
  EXPECT_NEAR(ward::ward_specular(n, l, v, a), 3.14159265f * ci * f, 1e-5f * 3.14159265f * ci * f);
}

TEST(ShaderTwin, Equation3And7) {
  Material m;
  m.rho_d = 0.5f;
  m.rho_s = 0.0f;
  m.ambient = 0.0f;
  m.base_color = glm::vec3(1.0f);
  ShadingContext ctx;  // a light in front: on the observer's side as it is
  ctx.effects = Effects{Effects::ReversedDiffuse};
  ctx.light_dir = ctx.front_light_dir = {0, 0, 1};
  ward::Sample s{{0, 0, 1}, {0, 0, 1}, glm::vec3(1.0f)};
  // Eq. 7: 1 - diffuse, with diffuse = rho_d * cos = 0.5.
  EXPECT_NEAR(shade(s, m, ctx).r, 0.5f, 1e-6f);
  // Eq. 3: L_i - a L_i - I_front with L_i = 2, a = 0.1: 2 - 0.2 - 0.5 * 2 = 0.8. The values
  // separate the terms: ignoring L_i gives 0.4, ignoring a gives 1.0, ignoring both Eq. 7's 0.5.
  m.incident = 2.0f;
  m.absorption = 0.1f;
  EXPECT_NEAR(shade(s, m, ctx).r, 0.8f, 1e-6f);
  // Eq. 6: ambient + diffuse + specular.
  ctx.effects = Effects{Effects::Ambient};
  m.ambient = 0.1f;
  EXPECT_NEAR(shade(s, m, ctx).r, 0.1f * 0.5f + 0.5f * 2.0f, 1e-6f);
}

TEST(ShaderTwin, HardCasesStayFinite) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  int checked = 0;
  for (float alpha : {0.0f, 1e-6f, 1e-4f, 1e-3f, 0.5f, 1.0f, 10.0f, nan})
    for (float rho : {0.0f, 1.0f})
      for (float grazing : {1.0f, 1e-2f, 1e-4f, 1e-7f, 0.0f, -1e-7f})
        for (float nlen : {0.0f, 1e-30f, 1.0f, 1e20f})
          for (uint32_t bits : {0u, 1u, 3u, 19u, 8u, 11u, 27u, 32u, 35u, 43u, 59u, 63u}) {
            Material m;
            m.alpha = alpha;
            m.rho_s = m.rho_d = rho;
            // Light and view both at grazing angles (cos theta = grazing), in opposite azimuths:
            // the half vector is near the normal while 1/sqrt(ci co) diverges.
            const float s2 = std::sqrt(std::max(0.0f, 1 - grazing * grazing));
            const glm::vec3 l(s2, 0, grazing), v(-s2, 0, grazing);
            static const Environment env = make_procedural_environment();
            ShadingContext ctx;
            ctx.effects = Effects{bits};
            ctx.light_dir = ctx.front_light_dir = l;
            ctx.environment = &env;
            ctx.front_sh = env.irradiance_sh;
            // The boundary: roughness as alpha (0, tiny, 10, NaN), index 1 (matched), 2.5 or NaN.
            ctx.medium = {glm::vec3(0.5f), 0.9f, 0.0f, glm::vec3(0.0f), {rho > 0.0f ? 2.5f : std::isnan(alpha) ? nan : 1.0f, alpha}};
            // Thickness NaN, negative, ordinary and infinite, with the normal's lengths.
            const float thick = nlen == 0.0f ? nan : nlen < 1.0f ? -1.0f : nlen == 1.0f ? 0.5f : inf;
            const glm::vec3 c = shade({glm::vec3(0, 0, nlen), v, glm::vec3(1.0f), thick}, m, ctx);
            for (int k = 0; k < 3; ++k) {
              ASSERT_TRUE(std::isfinite(c[k])) << alpha << " " << rho << " " << grazing << " " << nlen;
              ASSERT_GE(c[k], 0.0f);
              ASSERT_LE(c[k], ward::kMaxRadiance);
            }
            ++checked;
          }
  EXPECT_EQ(checked, 8 * 2 * 6 * 4 * 12);
  // Back-facing: a light below the horizon gives no diffuse and no specular.
  EXPECT_EQ(ward::ward_specular({0, 0, 1}, {0, 0, -1}, {0, 0, 1}, 0.1f), 0.0f);
  // tan^2 delta near 90 degrees: the lobe vanishes instead of overflowing.
  EXPECT_EQ(ward::ward_specular({0, 0, 1}, glm::normalize(glm::vec3(1, 0, 1e-6f)), glm::normalize(glm::vec3(1, 0, 1e-6f)), 1e-4f), 0.0f);
  (void)inf;
}

TEST(ShaderTwin, EnvironmentIrradianceOfAUniformSkyIsPi) {
  Image white(64, 32, 3, 1.0f);
  Result<Environment> env = make_environment(white, "white");
  ASSERT_TRUE(env.ok());
  for (glm::vec3 n : {glm::vec3(0, 1, 0), glm::vec3(1, 0, 0), glm::normalize(glm::vec3(1, -1, 1))}) {
    const glm::vec3 e = environment_irradiance(*env, n);
    EXPECT_NEAR(e.g, 3.14159265f, 0.01f);  // E = pi L for L = 1 everywhere
    EXPECT_NEAR(environment_prefiltered(*env, n, 0.1f).g, 1.0f, 1e-4f);
  }
  EXPECT_FALSE(make_environment(Image(30, 10, 3, 1.0f), "odd.hdr").ok());
  EXPECT_FALSE(make_environment(Image(64, 32, 3, 0.0f), "black.hdr").ok());
}

}  // namespace
}  // namespace lucent
