// Print textures (printing paper §3.2-3.3): Eq. 2, the sub-band Michelson contrast, the
// shading-pattern index, the selection renderer's irradiance, and the selection end to end.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <sstream>

#include "bake/ao_integrator.h"
#include "core/colour.h"
#include "bake/baker.h"
#include "core/default_scene.h"
#include "io/image_io.h"
#include "render/environment.h"
#include "test_support.h"
#include "textures/eq2.h"
#include "textures/metrics.h"
#include "textures/override.h"
#include "textures/selection.h"
#include "textures/selection_render.h"

namespace lucent::textures {
namespace {

constexpr double kPi = 3.14159265358979323846;

// --- Eq. 2 ---------------------------------------------------------------------------------------

TEST(Eq2, OnAGrayRampEqualsTheFormula) {
  Image ramp(256, 1, 1);
  for (int i = 0; i < 256; ++i) ramp.at(i, 0, 0) = float(i) / 255.0f;
  for (const Eq2Params& p : default_grid()) {
    Result<Image> out = apply_eq2(ramp, p, "ramp", AoEncoding::Linear);
    ASSERT_TRUE(out.ok());
    for (int i = 0; i < 256; ++i) {
      // The paper's formula written out again, independently: (256 - t) ((255 - I) / 255)^(1/g) + t, clamped.
      const double expect = std::min(255.0, (256.0 - p.threshold) * std::pow((255.0 - i) / 255.0, 1.0 / p.gamma) + p.threshold);
      EXPECT_NEAR(out->at(i, 0, 0) * 255.0, expect, 2e-4) << "t " << p.threshold << " g " << p.gamma << " I " << i;
    }
  }
  // Two values by hand: t = 128, g = 1, I = 0 -> 256 clamped to 255; I = 255 -> 128.
  EXPECT_DOUBLE_EQ(eq2(0, {128, 1}), 255.0);
  EXPECT_DOUBLE_EQ(eq2(255, {128, 1}), 128.0);
  EXPECT_DOUBLE_EQ(eq2(127.5, {64, 1}), 192.0 * 0.5 + 64.0);
}

TEST(Eq2, TheAoEncodingSetsTheGrayLevelsItWorksOn) {
  // AO 0.5 as a Blender 8-bit PNG stores it: 255 x the sRGB encoding, 1.055 0.5^(1/2.4) - 0.055,
  // = 187.52 (188 once rounded); linear: 127.5; stored: the value as it is.
  const double srgb_half = 255.0 * (1.055 * std::pow(0.5, 1.0 / 2.4) - 0.055);
  EXPECT_NEAR(ao_gray_level(0.5, AoEncoding::Srgb), srgb_half, 1e-3);
  EXPECT_NEAR(srgb_half, 187.52, 0.01);
  EXPECT_DOUBLE_EQ(ao_gray_level(0.5, AoEncoding::Linear), 127.5);
  EXPECT_DOUBLE_EQ(ao_gray_level(0.5, AoEncoding::Stored), 127.5);
  // Low AO (crevices) is where they differ most: AO 0.002 is 0.51 as linear, 6.6 as sRGB (the
  // linear segment 12.92 x).
  EXPECT_NEAR(ao_gray_level(0.002, AoEncoding::Srgb), 255.0 * 12.92 * 0.002, 1e-3);
  for (AoEncoding e : {AoEncoding::Srgb, AoEncoding::Linear, AoEncoding::Stored}) {
    EXPECT_DOUBLE_EQ(ao_gray_level(0.0, e), 0.0);
    EXPECT_NEAR(ao_gray_level(1.0, e), 255.0, 1e-4);
    EXPECT_NEAR(ao_gray_level(1.7, e), 255.0, 1e-4);  // clamped
    Result<AoEncoding> back = parse_ao_encoding(ao_encoding_name(e));
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, e);
  }
  EXPECT_FALSE(parse_ao_encoding("gamma22").ok());
  // Through Eq. 2 (t = 128, g = 1): 128 (255 - I) / 255 + 128.
  Image ao(1, 1, 1, 0.5f);
  Result<Image> s = apply_eq2(ao, {128, 1}, "ao", AoEncoding::Srgb), l = apply_eq2(ao, {128, 1}, "ao", AoEncoding::Linear);
  ASSERT_TRUE(s.ok() && l.ok());
  EXPECT_NEAR(s->pixels[0] * 255.0, 128.0 * (255.0 - srgb_half) / 255.0 + 128.0, 1e-3);
  EXPECT_NEAR(l->pixels[0] * 255.0, 128.0 * 0.5 + 128.0, 1e-3);
}

TEST(Eq2, RefusesThresholdsOutsideTheGrayRangeAndGammasThatAreNotPositive) {
  for (double t : {0.0, 0.5, 255.5, 256.0, -3.0, double(NAN)}) {
    Status s = check_eq2({t, 1.0});
    ASSERT_FALSE(s.ok()) << t;
    EXPECT_NE(s.error().message.find("threshold"), std::string::npos);
    EXPECT_EQ(s.error().exit_code(), 2);
  }
  for (double g : {0.0, -1.0, double(INFINITY), double(NAN)}) {
    Status s = check_eq2({128, g});
    ASSERT_FALSE(s.ok()) << g;
    EXPECT_NE(s.error().message.find("gamma"), std::string::npos);
  }
  EXPECT_TRUE(check_eq2({1, 0.01}).ok());
  EXPECT_TRUE(check_eq2({255, 100}).ok());
}

TEST(Eq2, ExtremeParametersStayFiniteAndInRange) {
  for (Eq2Params p : {Eq2Params{1, 0.01}, Eq2Params{1, 100}, Eq2Params{255, 0.01}, Eq2Params{255, 100}, Eq2Params{1, 1}}) {
    for (double i : {-5.0, 0.0, 0.5, 1.0, 128.0, 254.5, 255.0, 300.0}) {
      const double v = eq2(i, p);
      ASSERT_TRUE(std::isfinite(v)) << p.threshold << " " << p.gamma << " " << i;
      EXPECT_GE(v, p.threshold - 1e-12);
      EXPECT_LE(v, 255.0);
    }
  }
  EXPECT_DOUBLE_EQ(eq2(0, {1, 1}), 255.0);        // 256 before the clamp
  EXPECT_DOUBLE_EQ(eq2(100, {255, 2.5}), 255.0);  // threshold 255: a flat texture
  EXPECT_DOUBLE_EQ(eq2(255, {1, 0.01}), 1.0);     // fully open stays at the threshold
  EXPECT_NEAR(eq2(254, {1, 0.01}), 1.0, 1e-9);    // (1/255)^100 underflows towards 0, not to NaN
}

TEST(Eq2, ANanTexelIsRefusedNamingTheTexel) {
  Image ao(8, 4, 1, 0.5f);
  ao.at(3, 2, 0) = NAN;
  Result<Image> out = apply_eq2(ao, {128, 1}, "ao.exr", AoEncoding::Srgb);
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.error().message.find("ao.exr"), std::string::npos);
  EXPECT_NE(out.error().message.find("texel (3, 2)"), std::string::npos);
  EXPECT_NE(out.error().message.find("NaN"), std::string::npos);
  EXPECT_FALSE(check_ao(ao, "ao.exr").ok());
}

TEST(Eq2, TheDefaultGridIsThePapersTwentyEight) {
  const std::vector<Eq2Params> g = default_grid();
  ASSERT_EQ(g.size(), 28u);
  EXPECT_EQ(g[0].threshold, 1);
  EXPECT_EQ(g[0].gamma, 0.5);
  EXPECT_EQ(g[7].threshold, 64);
  EXPECT_EQ(g[27].threshold, 192);
  EXPECT_EQ(g[27].gamma, 3.0);
  EXPECT_EQ(candidate_name(g[10]), "t064_g1.50");
}

TEST(Eq2, SrgbRoundTripsAndQuantisesToTheByte) {
  for (int i = 0; i <= 255; ++i) EXPECT_NEAR(srgb_encode(srgb_decode(float(i) / 255)) * 255, i, 1e-3);
  EXPECT_EQ(quantize_8bit(127.4f / 255), 127.0f / 255);
  EXPECT_EQ(quantize_8bit(2.0f), 1.0f);
}

// --- metric 1: sub-band Michelson contrast ------------------------------------------------------

MetricImage grating(int w, int h, double mean, double amplitude, double cycles) {
  MetricImage m;
  m.width = w;
  m.height = h;
  m.mask.assign(size_t(w) * size_t(h), 1);
  m.value.resize(m.mask.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.value[size_t(y) * size_t(w) + size_t(x)] = float(mean + amplitude * std::cos(2 * kPi * cycles * x / w));
  return m;
}

TEST(SubbandContrast, AGratingsContrastLandsInTheBandHoldingItsFrequency) {
  // 480 wide, 120 cycles per image width: band 6 (centre 120) passes it with gain 1, so the
  // sub-band plus the mean is the grating itself and its Michelson contrast is a / m = 0.4.
  const MetricImage g = grating(480, 64, 0.5, 0.2, 120);
  Result<SubbandAnalyzer> an = SubbandAnalyzer::make(480, 64, FilterBank{});
  ASSERT_TRUE(an.ok());
  Result<ContrastScore> s = an->score(g, g.mask);
  ASSERT_TRUE(s.ok());
  ASSERT_EQ(s->michelson.size(), 10u);
  EXPECT_NEAR(s->michelson[0], 0.4, 1e-6);  // the image itself
  EXPECT_NEAR(s->michelson[6], 0.4, 1e-4);
  // The neighbours (centres 20 away, FWHM 20) pass exp(-4 ln 2) = 1/16 of it; the rest nothing.
  EXPECT_NEAR(s->michelson[5], 0.4 / 16, 1e-4);
  EXPECT_NEAR(s->michelson[7], 0.4 / 16, 1e-4);
  for (size_t b : {1u, 2u, 3u, 8u, 9u}) EXPECT_LT(s->michelson[b], 1e-3) << b;
  EXPECT_NEAR(s->michelson_mean, (0.4 + 0.4 + 2 * 0.025) / 10, 2e-4);
  // RMS contrast of a cosine: (a / sqrt 2) / m.
  EXPECT_NEAR(s->rms[0], 0.2 / std::sqrt(2.0) / 0.5, 1e-4);
  EXPECT_NEAR(s->rms[6], 0.2 / std::sqrt(2.0) / 0.5, 1e-4);
}

TEST(SubbandContrast, ConstantAndBlackImagesHaveZeroContrast) {
  Result<SubbandAnalyzer> an = SubbandAnalyzer::make(64, 64, FilterBank{{8, 16, 24}, 8});
  ASSERT_TRUE(an.ok());
  for (float v : {0.0f, 0.37f, 1.0f}) {
    MetricImage m = grating(64, 64, v, 0.0, 1);
    Result<ContrastScore> s = an->score(m, m.mask);
    ASSERT_TRUE(s.ok());
    for (double c : s->michelson) EXPECT_NEAR(c, 0.0, 1e-6) << v;
    for (double c : s->rms) EXPECT_NEAR(c, 0.0, 1e-6) << v;
  }
}

TEST(SubbandContrast, EmptyMaskIsRefusedAndOnePixelIsZero) {
  Result<SubbandAnalyzer> an = SubbandAnalyzer::make(32, 32, FilterBank{{4, 8}, 4});
  ASSERT_TRUE(an.ok());
  MetricImage m = grating(32, 32, 0.5, 0.3, 3);
  std::vector<uint8_t> none(m.mask.size(), 0), one(m.mask.size(), 0);
  EXPECT_FALSE(an->score(m, none).ok());
  one[17 * 32 + 5] = 1;
  Result<ContrastScore> s = an->score(m, one);
  ASSERT_TRUE(s.ok());
  for (double c : s->michelson) EXPECT_EQ(c, 0.0);
  EXPECT_FALSE(michelson(m.value, none).ok());
}

TEST(SubbandContrast, BandsAboveNyquistAreRefused) {
  Result<SubbandAnalyzer> an = SubbandAnalyzer::make(256, 256, FilterBank{});
  ASSERT_FALSE(an.ok());
  EXPECT_NE(an.error().message.find("Nyquist"), std::string::npos);
  EXPECT_NE(an.error().message.find("band 7"), std::string::npos);
  EXPECT_FALSE(SubbandAnalyzer::make(512, 512, FilterBank{{20}, 0}).ok());
}

TEST(SubbandContrast, TheBlurredMaskKeepsTheInteriorAndDropsTheRim) {
  MetricImage m;
  m.width = m.height = 101;
  m.mask.assign(101 * 101, 0);
  m.value.assign(m.mask.size(), 0.5f);
  for (int y = 0; y < 101; ++y)
    for (int x = 0; x < 101; ++x)
      if ((x - 50) * (x - 50) + (y - 50) * (y - 50) <= 40 * 40) m.mask[size_t(y) * 101 + size_t(x)] = 1;
  const std::vector<uint8_t> b = blurred_mask(m, {.blur_sigma_px = 4, .keep_above = 0.99});
  EXPECT_EQ(b[50 * 101 + 50], 1);
  // A point on the rim (x = 90) and one 4 pixels inside are dropped; 16 pixels inside is kept.
  EXPECT_EQ(b[50 * 101 + 90], 0);
  EXPECT_EQ(b[50 * 101 + 86], 0);
  EXPECT_EQ(b[50 * 101 + 74], 1);
  for (size_t i = 0; i < b.size(); ++i) EXPECT_LE(b[i], m.mask[i]);
}

// --- metric 2: shading-pattern index ------------------------------------------------------------

TEST(ShadingPatternIndex, InvertedShadingChangesEveryPixelAndMonotoneChangesNone) {
  MetricImage a;
  a.width = 10;
  a.height = 10;
  a.mask.assign(100, 1);
  a.value.resize(100);
  for (int i = 0; i < 100; ++i) a.value[size_t(i)] = float(i) / 100.0f;
  MetricImage inv = a, sq = a;
  for (int i = 0; i < 100; ++i) {
    inv.value[size_t(i)] = 1.0f - a.value[size_t(i)];
    sq.value[size_t(i)] = a.value[size_t(i)] * a.value[size_t(i)] * 0.5f;  // darker, same order
  }
  EXPECT_DOUBLE_EQ(*shading_pattern_index(a, a), 0.0);
  EXPECT_DOUBLE_EQ(*shading_pattern_index(a, sq), 0.0);
  EXPECT_DOUBLE_EQ(*shading_pattern_index(a, inv), 1.0);
  // Half the pixels swapped between the halves' classes: a quarter of them per side.
  MetricImage half = a;
  for (int i = 0; i < 25; ++i) std::swap(half.value[size_t(i)], half.value[size_t(99 - i)]);
  EXPECT_DOUBLE_EQ(*shading_pattern_index(a, half), 0.5);
  MetricImage empty = a;
  empty.mask.assign(100, 0);
  EXPECT_FALSE(shading_pattern_index(empty, empty).ok());
}

// --- the selection renderer ---------------------------------------------------------------------

Image constant_env(float value, bool sky_only) {
  Image img(64, 32, 3, value);
  if (sky_only)
    for (int y = 16; y < 32; ++y)
      for (int x = 0; x < 64; ++x)
        for (int c = 0; c < 3; ++c) img.at(x, y, c) = 0.0f;  // below the horizon: black
  return img;
}

// A 2 x 2 plane through the origin with normal n (built in xz for +y, then turned).
Mesh plane(bool vertical) {
  Mesh m;
  if (vertical) m.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};  // normal +z
  else m.positions = {{-1, 0, 1}, {1, 0, 1}, {1, 0, -1}, {-1, 0, -1}};           // normal +y
  m.indices = {0, 1, 2, 0, 2, 3};
  m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  compute_smooth_normals(m);
  return m;
}

TEST(EnvironmentSampler, ItsPdfIntegratesToOneAndMatchesItsSamples) {
  Result<EnvironmentSampler> env = EnvironmentSampler::make(procedural_environment_image(), "procedural");
  ASSERT_TRUE(env.ok());
  // E[1 / pdf] over the distribution is the sphere's solid angle, 4 pi.
  double sum = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    float pdf;
    glm::vec3 l;
    const glm::vec3 d = env->sample((i + 0.5) / n, std::fmod(i * 0.6180339887498949, 1.0), pdf, l);
    ASSERT_GT(pdf, 0.0f);
    EXPECT_NEAR(env->pdf(d), pdf, 2e-3 * pdf + 1e-6);
    sum += 1.0 / pdf;
  }
  EXPECT_NEAR(sum / n, 4 * kPi, 0.02 * 4 * kPi);
  EXPECT_FALSE(EnvironmentSampler::make(Image(8, 4, 3, 0.0f), "black.hdr").ok());
  Image bad(8, 4, 3, 1.0f);
  bad.at(2, 1, 0) = NAN;
  Result<EnvironmentSampler> b = EnvironmentSampler::make(bad, "bad.exr");
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find("pixel (2, 1)"), std::string::npos);
}

struct PlaneCase {
  bool vertical, sky_only;
  double expect;  // E / pi for L = 1
};

TEST(SelectionRender, IrradianceOfAPlaneMatchesTheClosedForm) {
  // L = 1 everywhere: E / pi = 1. Sky only (y > 0): 1 for a plane facing up, 1/2 for a vertical one.
  for (PlaneCase c : {PlaneCase{false, false, 1.0}, PlaneCase{false, true, 1.0}, PlaneCase{true, true, 0.5},
                      PlaneCase{true, false, 1.0}}) {
    const Mesh m = plane(c.vertical);
    auto scene = raytrace::RayScene::build(m);
    ASSERT_TRUE(scene.ok());
    Result<EnvironmentSampler> env = EnvironmentSampler::make(constant_env(1.0f, c.sky_only), "test");
    ASSERT_TRUE(env.ok());
    RenderOptions o;
    o.width = o.height = 48;
    o.spp = 64;
    o.view_direction = c.vertical ? glm::vec3(0.2f, 0.1f, 1.0f) : glm::vec3(0.2f, 1.0f, 0.3f);
    Result<SelectionFrame> f = trace_frame(**scene, m, *env, o);
    ASSERT_TRUE(f.ok());
    double sum = 0, worst = 0;
    size_t n = 0;
    for (size_t p = 0; p < f->mask.size(); ++p)
      if (f->mask[p]) {
        sum += f->white[p].y;
        worst = std::max(worst, std::abs(f->white[p].y - c.expect));
        ++n;
      }
    ASSERT_GT(n, 300u);
    // The mean over many pixels within 1 %, every pixel within 10 % (64 MIS iterations).
    EXPECT_NEAR(sum / double(n), c.expect, 0.01 * c.expect) << c.vertical << c.sky_only;
    EXPECT_LT(worst, 0.1 * c.expect) << c.vertical << c.sky_only;
  }
}

TEST(SelectionRender, PathTracingWithoutBouncesAgreesWithTheFactorisedRender) {
  Mesh m = make_default_scene();
  bake::BakeOptions bo;
  bo.resolution = 128;
  bo.samples = 8;
  Result<bake::BakeResult> b = bake::bake_ao(m, bo);
  ASSERT_TRUE(b.ok());
  auto scene = raytrace::RayScene::build(b->mesh);
  ASSERT_TRUE(scene.ok());
  Result<EnvironmentSampler> env = EnvironmentSampler::make(procedural_environment_image(), "procedural");
  ASSERT_TRUE(env.ok());
  RenderOptions o;
  o.width = o.height = 40;
  o.spp = 256;
  Result<SelectionFrame> f = trace_frame(**scene, b->mesh, *env, o);
  ASSERT_TRUE(f.ok());
  const Image albedo = candidate_albedo(b->ao, {64, 1.5}, AoEncoding::Srgb);
  const std::vector<glm::vec3> direct = shade_direct(*f, &albedo);
  Result<std::vector<glm::vec3>> pt0 = shade_path_traced(**scene, b->mesh, *env, *f, &albedo, o);
  o.bounces = 2;
  Result<std::vector<glm::vec3>> pt2 = shade_path_traced(**scene, b->mesh, *env, *f, &albedo, o);
  ASSERT_TRUE(pt0.ok() && pt2.ok());
  double s_direct = 0, s0 = 0, s2 = 0;
  for (size_t p = 0; p < direct.size(); ++p) {
    s_direct += direct[p].y;
    s0 += (*pt0)[p].y;
    s2 += (*pt2)[p].y;
    for (int k = 0; k < 3; ++k) ASSERT_TRUE(std::isfinite((*pt2)[p][k]));
  }
  EXPECT_NEAR(s0 / s_direct, 1.0, 0.02);  // the same estimator, other random numbers
  EXPECT_GT(s2, s0);                      // interreflections only add light
  EXPECT_FALSE(shade_path_traced(**scene, b->mesh, *env, *f, &albedo, {.bounces = 17}).ok());
}

TEST(SelectionRender, AFrontBoothLightsASphereByTheCosineToTheEyePlusTheAmbient) {
  // The front booth's light comes from the camera: on a convex sphere a pixel's E / pi is
  // n . to_eye (no point facing the light is shadowed) plus the shader's ambient 0.05, exactly;
  // points facing away get the ambient alone. Pixels near the terminator (n . l < 0.2, where a
  // facet's shadow ray may graze its neighbour) are left out.
  Mesh sphere = test::icosphere(1.0f, 4);
  bake::BakeOptions bo;
  bo.resolution = 64;
  bo.samples = 4;
  Result<bake::BakeResult> b = bake::bake_ao(sphere, bo);
  ASSERT_TRUE(b.ok());
  auto scene = raytrace::RayScene::build(b->mesh);
  ASSERT_TRUE(scene.ok());
  Result<EnvironmentSampler> env = EnvironmentSampler::make(procedural_environment_image(), "procedural");
  ASSERT_TRUE(env.ok());
  RenderOptions o;
  o.width = o.height = 48;
  o.lighting = "front";
  Result<SelectionFrame> f = trace_frame(**scene, b->mesh, *env, o);
  ASSERT_TRUE(f.ok()) << f.error().message;
  const glm::vec3 l = glm::normalize(o.view_direction);
  int lit = 0;
  for (size_t p = 0; p < f->mask.size(); ++p) {
    if (!f->mask[p]) continue;
    const float c = glm::dot(f->normal[p], l);
    if (c > 0.2f) {
      EXPECT_NEAR(f->white[p].y, c + 0.05f, 1e-5f) << p;
      ++lit;
    }
  }
  EXPECT_GT(lit, 400);  // of the ~1,500 pixels the sphere covers
  // The back booth lights the far side: from the front camera every visible point facing the eye
  // more than 60 degrees off the light (30 above the line of sight, behind) gets only the ambient.
  o.lighting = "back";
  Result<SelectionFrame> back = trace_frame(**scene, b->mesh, *env, o);
  ASSERT_TRUE(back.ok());
  size_t dark = 0, object = 0;
  for (size_t p = 0; p < back->mask.size(); ++p)
    if (back->mask[p]) {
      ++object;
      dark += std::abs(back->white[p].y - 0.05f) < 1e-6f;
    }
  EXPECT_GT(double(dark) / double(object), 0.5);
  o.lighting = "sunset";
  EXPECT_FALSE(trace_frame(**scene, b->mesh, *env, o).ok());
}

// Blender's Filmic for a gray scene-linear v, computed here from the LUT files of Blender's
// config.ocio without OCIO: the Filmic Log allocation (lg2 over [-12.473931188, 12.526068812]),
// the 65^3 desaturation cube on its neutral diagonal (linear between diagonal nodes, which is what
// tetrahedral interpolation does there), the allocation uniform over [0, 0.66], then
// filmic_to_0-70_1-03.spi1d with linear interpolation.
double filmic_by_hand(double v) {
  const std::filesystem::path dir = std::filesystem::path(kBlenderOcioConfig).parent_path() / "filmic";
  static std::vector<double> diagonal, curve;
  if (diagonal.empty()) {
    std::istringstream cube(test::read_file(dir / "filmic_desat65cube.spi3d"));
    std::string line;
    for (int i = 0; i < 3; ++i) std::getline(cube, line);
    for (int r, g, b; cube >> r >> g >> b;) {
      double x, y, z;
      cube >> x >> y >> z;
      if (r == g && g == b) diagonal.push_back(x);
    }
    std::istringstream lut(test::read_file(dir / "filmic_to_0-70_1-03.spi1d"));
    while (std::getline(lut, line) && line.find('{') == std::string::npos) {}
    for (double x; lut >> x;) curve.push_back(x);
  }
  auto lerp = [](const std::vector<double>& t, double x) {
    const double f = std::clamp(x, 0.0, 1.0) * double(t.size() - 1);
    const size_t i = std::min(t.size() - 2, size_t(f));
    return t[i] + (f - double(i)) * (t[i + 1] - t[i]);
  };
  const double log_alloc = std::clamp((std::log2(v) + 12.473931188) / 25.0, 0.0, 1.0);
  return lerp(curve, lerp(diagonal, log_alloc) / 0.66);
}

TEST(SelectionRender, FilmicIsBlendersAndStandardIsTheSrgbCurve) {
  if (!std::filesystem::exists(kBlenderOcioConfig))
    FAIL() << kBlenderOcioConfig << " is missing: install the Debian package blender-data (scripts/bootstrap.sh does)";
  Result<ViewTransform> filmic = make_view_transform("filmic");
  ASSERT_TRUE(filmic.ok()) << filmic.error().message;
  const ViewTransform standard;
  for (double v : {0.002, 0.01, 0.05, 0.18, 0.5, 1.0, 4.0, 16.0}) {
    EXPECT_NEAR(filmic->display(float(v)), filmic_by_hand(v), 2e-3) << v;
    EXPECT_FLOAT_EQ(standard.display(float(v)), srgb_encode(float(v)));
  }
  // Filmic keeps latitude above 1 where Standard clips, and is monotone.
  EXPECT_LT(filmic->display(1.0f), 0.9f);
  EXPECT_GT(filmic->display(16.0f), filmic->display(4.0f));
  for (size_t i = 1; i < filmic->table.size(); ++i) ASSERT_GE(filmic->table[i], filmic->table[i - 1]) << i;
  EXPECT_TRUE(std::isfinite(filmic->display(0.0f)) && std::isfinite(filmic->display(NAN)));
  EXPECT_FALSE(make_view_transform("agx").ok());
  Result<ViewTransform> missing = make_view_transform("filmic", "/nonexistent/config.ocio");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent/config.ocio"), std::string::npos);
}

TEST(SelectionRender, ViewsGoRoundTheUpAxis) {
  const glm::vec3 v(0.35f, 0.25f, 1.0f);
  EXPECT_EQ(turned_view(v, 0, 4), v);
  const glm::vec3 q = turned_view(v, 1, 4);  // 90 degrees about +y: (x, z) -> (z, -x)
  EXPECT_NEAR(q.x, 1.0f, 1e-6f);
  EXPECT_NEAR(q.y, 0.25f, 1e-6f);
  EXPECT_NEAR(q.z, -0.35f, 1e-6f);
  const glm::vec3 h = turned_view(v, 2, 4);
  EXPECT_NEAR(h.x, -0.35f, 1e-6f);
  EXPECT_NEAR(h.z, -1.0f, 1e-6f);
  EXPECT_NEAR(glm::length(turned_view(v, 3, 7)), glm::length(v), 1e-6f);
}

// --- the selection ------------------------------------------------------------------------------

// A baked default scene, its ray scene, the procedural environment and selection options for a
// 128-pixel render (the filter bank scaled to fit it).
struct SmallSelection {
  Result<bake::BakeResult> bake = Error::runtime("not baked");
  std::unique_ptr<raytrace::RayScene> scene;
  Result<EnvironmentSampler> env = Error::runtime("no environment");
  SelectionOptions options;
};
SmallSelection small_selection(int subdivisions, int bake_samples, int spp) {
  SmallSelection s;
  bake::BakeOptions bo;
  bo.resolution = 128;
  bo.samples = bake_samples;
  s.bake = bake::bake_ao(make_default_scene({.subdivisions = subdivisions}), bo);
  if (s.bake) {
    auto scene = raytrace::RayScene::build(s.bake->mesh);
    if (scene) s.scene = std::move(scene).value();
  }
  s.env = EnvironmentSampler::make(procedural_environment_image(), "procedural");
  s.options.render.width = s.options.render.height = 128;
  s.options.render.spp = spp;
  s.options.bank.centres = {8, 16, 24, 32, 40, 48, 56, 64};  // fits a 128-pixel render
  s.options.bank.fwhm = 8;
  return s;
}


TEST(Selection, RobustChoiceAggregatesEveryConditionsScores) {
  // Two views x two booths: condition 0 is the single-view selection itself; each candidate's
  // mean and worst scores are those of the four conditions; texture 1 by the mean has the lowest
  // mean contrast, by the worst case the lowest largest; texture 2 likewise the largest (smallest)
  // pattern index.
  SmallSelection sel = small_selection(4, 16, 8);
  ASSERT_TRUE(sel.bake.ok() && sel.scene && sel.env.ok());
  Result<bake::BakeResult>& b = sel.bake;
  std::unique_ptr<raytrace::RayScene>* scene = &sel.scene;
  Result<EnvironmentSampler>& env = sel.env;
  SelectionOptions& o = sel.options;
  Result<RobustResult> rr = select_robust(**scene, b->mesh, b->ao, "ao", *env, o, 2, {"diffused", "top"}, RobustRule::Worst);
  ASSERT_TRUE(rr.ok()) << rr.error().message;
  ASSERT_EQ(rr->results.size(), 4u);
  EXPECT_EQ(rr->lighting[1], "top");
  EXPECT_EQ(rr->view[2], 1);
  Result<SelectionResult> single = select_textures(**scene, b->mesh, b->ao, "ao", *env, o);
  ASSERT_TRUE(single.ok());
  EXPECT_EQ(single->texture1, rr->results[0].texture1);
  EXPECT_EQ(single->texture2, rr->results[0].texture2);
  const size_t n = rr->mean_contrast.size();
  ASSERT_EQ(n, 28u);
  size_t lo_mean = 0, lo_worst = 0, hi_mean = 0, hi_worst = 0;
  for (size_t i = 0; i < n; ++i) {
    double sum = 0, worst = -1, psum = 0, pworst = 2;
    for (const SelectionResult& r : rr->results) {
      sum += r.candidates[i].score;
      worst = std::max(worst, r.candidates[i].score);
      psum += r.candidates[i].pattern_index;
      pworst = std::min(pworst, r.candidates[i].pattern_index);
    }
    EXPECT_NEAR(rr->mean_contrast[i], sum / 4, 1e-12);
    EXPECT_EQ(rr->worst_contrast[i], worst);
    EXPECT_NEAR(rr->mean_pattern[i], psum / 4, 1e-12);
    EXPECT_EQ(rr->worst_pattern[i], pworst);
    if (rr->mean_contrast[i] < rr->mean_contrast[lo_mean]) lo_mean = i;
    if (rr->worst_contrast[i] < rr->worst_contrast[lo_worst]) lo_worst = i;
    if (rr->mean_pattern[i] > rr->mean_pattern[hi_mean]) hi_mean = i;
    if (rr->worst_pattern[i] > rr->worst_pattern[hi_worst]) hi_worst = i;
  }
  EXPECT_EQ(rr->texture1_mean, lo_mean);
  EXPECT_EQ(rr->texture1_worst, lo_worst);
  EXPECT_EQ(rr->texture2_mean, hi_mean);
  EXPECT_EQ(rr->texture2_worst, hi_worst);
  EXPECT_EQ(rr->chosen.texture1, lo_worst);  // the rule asked for
  EXPECT_EQ(rr->chosen.texture2, hi_worst);
  // The combined texture is of the chosen pair.
  ASSERT_TRUE(rr->chosen.has_combined);
  EXPECT_EQ(rr->chosen.combined.params.threshold, rr->chosen.candidates[lo_worst].params.threshold);
  EXPECT_EQ(rr->chosen.combined.second.gamma, rr->chosen.candidates[hi_worst].params.gamma);
  EXPECT_FALSE(select_robust(**scene, b->mesh, b->ao, "ao", *env, o, 0, {"diffused"}, RobustRule::Mean).ok());
  EXPECT_FALSE(select_robust(**scene, b->mesh, b->ao, "ao", *env, o, 2, {"noon"}, RobustRule::Mean).ok());
}

TEST(Selection, TheCombinedTextureIsTheWeightedMeanOfTheTwoGrayLevels) {
  Candidate c;
  c.params = {64, 1.5};
  c.second = {192, 0.5};
  c.weight = 0.25;
  for (double ao : {0.0, 0.1, 0.5, 0.93, 1.0}) {
    const double i = ao_gray_level(ao, AoEncoding::Srgb);
    EXPECT_NEAR(candidate_gray(c, ao, 0.0, AoEncoding::Srgb), 0.25 * eq2(i, c.params) + 0.75 * eq2(i, c.second), 1e-12);
  }
  EXPECT_EQ(candidate_label(c), "combined_w0.25");
  Candidate grid;
  grid.params = {64, 1.5};
  EXPECT_EQ(candidate_label(grid), "t064_g1.50");
  EXPECT_DOUBLE_EQ(candidate_gray(grid, 0.5, 0.9, AoEncoding::Linear), eq2(127.5, grid.params));
  grid.family = 1;  // the shading family reads the shading value
  EXPECT_DOUBLE_EQ(candidate_gray(grid, 0.5, 0.9, AoEncoding::Linear), eq2(0.9 * 255.0, grid.params));
  EXPECT_EQ(candidate_label(grid), "sss_t064_g1.50");
}

TEST(Selection, PicksTheExtremesOfItsOwnScoresAndAUniformTextureKeepsThePattern) {
  SmallSelection sel = small_selection(DefaultSceneOptions{}.subdivisions, 32, 16);
  ASSERT_TRUE(sel.bake.ok() && sel.scene && sel.env.ok());
  Result<bake::BakeResult>& b = sel.bake;
  std::unique_ptr<raytrace::RayScene>* scene = &sel.scene;
  Result<EnvironmentSampler>& env = sel.env;
  SelectionOptions& o = sel.options;
  Result<SelectionResult> r = select_textures(**scene, b->mesh, b->ao, "ao", *env, o);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->candidates.size(), 28u);
  for (const Candidate& c : r->candidates) {
    ASSERT_TRUE(std::isfinite(c.score));
    EXPECT_GE(c.pattern_index, 0.0);
    EXPECT_LE(c.pattern_index, 1.0);
    EXPECT_LE(r->candidates[r->texture1].score, c.score);
    EXPECT_GE(r->candidates[r->texture2].pattern_index, c.pattern_index);
    EXPECT_EQ(c.contrast.michelson.size(), 9u);
  }
  EXPECT_GT(r->metric_pixels, 500u);
  EXPECT_LT(r->metric_pixels, r->object_pixels);

  // A uniform AO texture makes every candidate a scaled copy of the white render: the pattern
  // holds (index 0 up to the clipped top percent) and the contrast of the image is the white one's.
  Image flat(64, 64, 1, 0.6f);
  o.grid = make_grid({64, 192}, {1.0, 2.0});
  Result<SelectionResult> u = select_textures(**scene, b->mesh, flat, "flat", *env, o);
  ASSERT_TRUE(u.ok());
  for (const Candidate& c : u->candidates) EXPECT_LT(c.pattern_index, 0.02);

  // Bad input: a NaN texel, an empty grid, a bad grid entry.
  Image nan_ao = b->ao;
  nan_ao.at(5, 7, 0) = NAN;
  Result<SelectionResult> bad = select_textures(**scene, b->mesh, nan_ao, "ao.exr", *env, o);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("texel (5, 7)"), std::string::npos);
  o.grid.clear();
  EXPECT_FALSE(select_textures(**scene, b->mesh, b->ao, "ao", *env, o).ok());
  o.grid = {{300, 1}};
  EXPECT_FALSE(select_textures(**scene, b->mesh, b->ao, "ao", *env, o).ok());
}

TEST(Selection, TiesGoByTheStatedRule) {
  std::vector<Candidate> c(4);
  for (size_t i = 0; i < 4; ++i) c[i].params = {double(i), 1};
  c[0].score = 0.2; c[0].pattern_index = 0.3;
  c[1].score = 0.1; c[1].pattern_index = 0.4;
  c[2].score = 0.1; c[2].pattern_index = 0.5;
  c[3].score = 0.3; c[3].pattern_index = 0.5;
  EXPECT_EQ(pick_texture1(c), 2u);  // 1 and 2 tie on score: 2 has the larger index
  EXPECT_EQ(pick_texture2(c), 2u);  // 2 and 3 tie on index: 2 has the lower contrast
  c[3].score = 0.1;
  EXPECT_EQ(pick_texture2(c), 2u);  // a full tie: the earlier one
}

// --- The experimenter's override -----------------------------------------------------------------

TEST(Override, MakesTheCandidateTheTextureAndRecordsTheMetricsChoice) {
  using test::read_file, test::TempDir, test::write_file;
  TempDir dir;
  const std::filesystem::path d = dir.path();
  std::filesystem::create_directories(d / "textures");
  // Two conditions' rows (--views 2), the first ending with the combined texture (no threshold).
  write_file(d / "scores.csv", "name,threshold,gamma\nt128_g1,128,1\nt200_g3,200,3\ncombined_w0.50,,\nt128_g1,128,1\nt200_g3,200,3\n");
  write_file(d / "selection.json", R"({"texture1": {"name": "t128_g1"}, "texture2": {"name": "t128_g1"}})");
  write_file(d / "textures" / "t200_g3.png", "the candidate's bytes");
  write_file(d / "texture2.png", "the metric's texture 2");

  Result<std::vector<std::string>> names = candidate_names(d);
  ASSERT_TRUE(names.ok());
  EXPECT_EQ(*names, (std::vector<std::string>{"t128_g1", "t200_g3"}));  // once each, without the combined
  EXPECT_FALSE(override_texture(d, 1, "combined_w0.50").ok());

  ASSERT_TRUE(override_texture(d, 2, "t200_g3").ok());
  EXPECT_EQ(read_file(d / "texture2.png"), "the candidate's bytes");
  const std::string record = read_file(d / "override.json");
  EXPECT_NE(record.find("\"candidate\": \"t200_g3\""), std::string::npos) << record;
  EXPECT_NE(record.find("\"chosen_by_the_metric\": \"t128_g1\""), std::string::npos) << record;
  EXPECT_EQ(record.find("texture1"), std::string::npos) << "only texture 2 was overridden: " << record;

  // An unknown candidate or a third texture is refused, and texture 2 stays as it was.
  Status unknown = override_texture(d, 2, "t999_g9");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("t999_g9"), std::string::npos);
  EXPECT_FALSE(override_texture(d, 3, "t200_g3").ok());
  EXPECT_EQ(read_file(d / "texture2.png"), "the candidate's bytes");
}

// The box filter behind the robust sheet's tiles, the fit's supersampled G-buffer and the app's
// panels: each output pixel the mean of its factor x factor block; a ragged edge is dropped; a
// factor past a side still gives one pixel, the last row or column standing in for the rest.
TEST(Downscale, AveragesWholeBlocksAndKeepsOnePixelWhereTheFactorPassesASide) {
  Image im(5, 3, 2, 0.0f);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 5; ++x) {
      im.at(x, y, 0) = float(x + 10 * y);
      im.at(x, y, 1) = 1.0f;
    }
  const Image half = downscale(im, 2);
  ASSERT_EQ(half.width, 2);
  ASSERT_EQ(half.height, 1);
  EXPECT_FLOAT_EQ(half.at(0, 0, 0), (0 + 1 + 10 + 11) / 4.0f);
  EXPECT_FLOAT_EQ(half.at(1, 0, 0), (2 + 3 + 12 + 13) / 4.0f);
  EXPECT_FLOAT_EQ(half.at(1, 0, 1), 1.0f);
  const Image one = downscale(im, 4);  // 4 > 3 rows: rows 0, 1, 2, 2
  ASSERT_EQ(one.width, 1);
  ASSERT_EQ(one.height, 1);
  EXPECT_FLOAT_EQ(one.at(0, 0, 0), (0 + 1 + 2 + 3) / 4.0f + (0 + 10 + 20 + 20) / 4.0f);
  EXPECT_EQ(downscale(im, 1).pixels, im.pixels);
}

}  // namespace
}  // namespace lucent::textures
