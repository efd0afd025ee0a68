// The volumetric path tracer against known answers: closed forms (Beer-Lambert, the white
// furnace, energy through a lossless dielectric, the single-scattering limit of a thin slab), the
// diffuse reflectance of a semi-infinite isotropic medium (Chandrasekhar's H-function), the local
// models against their normalisations, and hard cases that must stay finite.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <random>

#include <glm/geometric.hpp>

#include "core/default_scene.h"
#include "core/sobol.h"
#include "core/topology.h"
#include "pathtrace/compare.h"
#include "pathtrace/effects.h"
#include "pathtrace/fit.h"
#include "render/gl_context.h"
#include "pathtrace/path_tracer.h"
#include "pathtrace/scattering.h"
#include "pathtrace/shading_bake.h"
#include "render/stimulus_file.h"
#include "test_support.h"
#include "textures/selection_render.h"

namespace lucent {
namespace {

using pathtrace::Accumulator;
using pathtrace::Light;
using pathtrace::PathTracer;
using pathtrace::ReferenceOptions;
using pathtrace::ReferenceScene;

using test::icosphere;

using test::box;

// A constant environment (radiance `value` everywhere), or only above the horizon.
textures::EnvironmentSampler environment(float value, bool upper_only = false) {
  Image img(64, 32, 3, value);
  if (upper_only)
    for (int y = 16; y < 32; ++y)
      for (int x = 0; x < 64; ++x)
        for (int c = 0; c < 3; ++c) img.at(x, y, c) = 0.0f;
  return textures::EnvironmentSampler::make(img, "test").value();
}

// The medium's coefficients in mesh units: size_mm equal to the mesh's largest extent.
float extent_of(const Mesh& m) {
  const glm::vec3 e = compute_bounds(m).extent();
  return std::max(e.x, std::max(e.y, e.z));
}

Medium medium(const Mesh& mesh, glm::vec3 ss, glm::vec3 sa, float g, float ior, float rough = 0.0f) {
  Medium md;
  md.sigma_s = ss;
  md.sigma_a = sa;
  md.g = g;
  md.ior = ior;
  md.roughness = rough;
  md.size_mm = extent_of(mesh);
  return md;
}

std::unique_ptr<PathTracer> build(const ReferenceScene& s, ReferenceOptions o = {}) {
  auto r = PathTracer::build(s, o, "test");
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return r.ok() ? std::move(r).value() : nullptr;
}

// Möller-Trumbore: the distances along the ray to every triangle it crosses, sorted.
std::vector<double> crossings(const Mesh& m, const glm::dvec3& o, const glm::dvec3& d) {
  std::vector<double> ts;
  for (size_t i = 0; i < m.indices.size(); i += 3) {
    const glm::dvec3 a(m.positions[m.indices[i]]), b(m.positions[m.indices[i + 1]]), c(m.positions[m.indices[i + 2]]);
    const glm::dvec3 e1 = b - a, e2 = c - a, p = glm::cross(d, e2);
    const double det = glm::dot(e1, p);
    if (std::abs(det) < 1e-15) continue;
    const glm::dvec3 tv = o - a;
    const double u = glm::dot(tv, p) / det;
    if (u < 0 || u > 1) continue;
    const glm::dvec3 q = glm::cross(tv, e1);
    const double v = glm::dot(d, q) / det;
    if (v < 0 || u + v > 1) continue;
    const double t = glm::dot(e2, q) / det;
    if (t > 0) ts.push_back(t);
  }
  std::sort(ts.begin(), ts.end());
  return ts;
}

struct Stats {
  double mean = 0, se = 0;
};
Stats stats(const std::vector<double>& x) {
  Stats s;
  for (double v : x) s.mean += v;
  s.mean /= double(x.size());
  double var = 0;
  for (double v : x) var += (v - s.mean) * (v - s.mean);
  s.se = std::sqrt(var / double(x.size() - 1) / double(x.size()));
  return s;
}

// A size x size render of `mesh` filled with `m` under a uniform environment, looked at along -z.
Image render_in_furnace(const Mesh& mesh, const Medium& m, const textures::EnvironmentSampler& env, int size, int spp) {
  ReferenceScene s;
  s.mesh = &mesh;
  s.medium = m;
  s.light.kind = Light::Kind::Environment;
  s.light.environment = &env;
  s.camera = frame_bounds(compute_bounds(mesh), 1.0f, {0, 0, 1}, 1.3f);
  ReferenceOptions o;
  o.width = o.height = size;
  auto pt = build(s, o);
  if (!pt) return {};
  Accumulator acc(size, size);
  EXPECT_TRUE(pt->render(acc, 0, spp).ok());
  return acc.image();
}

// Channel c (or luminance for c < 0) of the pixels the object covers in every sample.
std::vector<double> covered(const Image& img, int c) {
  std::vector<double> v;
  for (size_t i = 0; i + 3 < img.pixels.size(); i += 4) {
    if (img.pixels[i + 3] != 1.0f) continue;
    v.push_back(c >= 0 ? img.pixels[i + size_t(c)]
                       : pathtrace::luminance({img.pixels[i], img.pixels[i + 1], img.pixels[i + 2]}));
  }
  return v;
}

// One render of `size` x `size` at `spp`: the mean luminance over the pixels the object covers
// in every sample, how many, and the render's noise estimate (Accumulator::noise).
struct ObjectRender {
  double mean = 0, noise = 0;
  size_t pixels = 0;
};
ObjectRender render_object(const ReferenceScene& s, ReferenceOptions o, int size, int spp) {
  ObjectRender r;
  o.width = o.height = size;
  auto pt = build(s, o);
  EXPECT_TRUE(pt);
  if (!pt) return r;
  Accumulator acc(size, size);
  EXPECT_TRUE(pt->render(acc, 0, spp).ok());
  const std::vector<double> lum = covered(acc.image(), -1);
  r.pixels = lum.size();
  r.mean = lum.empty() ? 0.0 : stats(lum).mean;
  r.noise = acc.noise();
  return r;
}

// --- local models ----------------------------------------------------------------------------------

TEST(Scattering, FresnelMatchesItsClosedFormsAndTotalInternalReflection) {
  // Normal incidence: ((n1 - n2) / (n1 + n2))^2, from either side.
  EXPECT_NEAR(pathtrace::fresnel_dielectric(1.0f, 1.0f, 1.5f), 0.04f, 1e-6f);
  EXPECT_NEAR(pathtrace::fresnel_dielectric(1.0f, 1.5f, 1.0f), 0.04f, 1e-6f);
  // Beyond the critical angle (41.8 degrees for 1.5) everything is reflected; grazing from outside too.
  EXPECT_EQ(pathtrace::fresnel_dielectric(std::cos(0.8f), 1.5f, 1.0f), 1.0f);
  EXPECT_NEAR(pathtrace::fresnel_dielectric(0.0f, 1.0f, 1.5f), 1.0f, 1e-6f);
  EXPECT_EQ(pathtrace::fresnel_dielectric(0.7f, 1.0f, 1.0f), 0.0f);  // index-matched: nothing reflected
  // Brewster's angle, tan(theta) = 1.5: the p-polarised part vanishes, so F = rs^2 / 2.
  const float tb = std::atan(1.5f), ct = std::cos(tb), st = std::sqrt(1 - (std::sin(tb) / 1.5f) * (std::sin(tb) / 1.5f));
  const float rs = (ct - 1.5f * st) / (ct + 1.5f * st);
  EXPECT_NEAR(pathtrace::fresnel_dielectric(ct, 1.0f, 1.5f), 0.5f * rs * rs, 1e-5f);
}

TEST(Scattering, HenyeyGreensteinIntegratesToOneWithMeanCosineG) {
  for (float g : {-0.9f, 0.0f, 0.5f, 0.95f}) {
    double total = 0, mean = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
      const double mu = -1.0 + 2.0 * (i + 0.5) / n;
      const double p = pathtrace::hg_phase(float(mu), g) * 2.0 * M_PI * (2.0 / n);
      total += p;
      mean += mu * p;
    }
    EXPECT_NEAR(total, 1.0, 2e-3) << g;
    EXPECT_NEAR(mean, g, 2e-3) << g;
    // Sampling reproduces the mean cosine (within 4 standard errors).
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<double> c;
    const glm::vec3 fwd = glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f));
    for (int i = 0; i < 20000; ++i) c.push_back(glm::dot(fwd, pathtrace::hg_sample(fwd, g, u(rng), u(rng))));
    const Stats s = stats(c);
    EXPECT_NEAR(s.mean, g, 4 * s.se + 1e-4) << g;
  }
}

TEST(PixelSamples, EveryPowerOfTwoRunIsStratifiedInEveryElementaryInterval) {
  // Owen-scrambled Sobol (core/sobol.h): for any seeds, the first 2^m points (and each further
  // aligned run of 2^m) put exactly one point in every box of 2^-a by 2^-(m-a) (a (0, m, 2)-net).
  for (uint32_t seed : {1u, 0x9e3779b9u, 123456789u})
    for (int m : {2, 4, 6, 8}) {
      const uint32_t n = 1u << m;
      for (uint32_t run = 0; run < 3; ++run)
        for (int a = 0; a <= m; ++a) {
          std::vector<int> count(n, 0);
          for (uint32_t k = run * n; k < (run + 1) * n; ++k) {
            float u, v;
            owen_sobol_2d(k, seed, seed * 2654435761u + 1u, u, v);
            ASSERT_TRUE(u > 0.0f && u < 1.0f && v > 0.0f && v < 1.0f);
            const uint32_t cx = uint32_t(u * float(1u << a)), cy = uint32_t(v * float(1u << (m - a)));
            ++count[(cy << a) | cx];
          }
          for (uint32_t c = 0; c < n; ++c) ASSERT_EQ(count[c], 1) << "seed " << seed << " m " << m << " a " << a;
        }
    }
}

TEST(PathTracer, StratifiedPixelPositionsCoverTheSilhouetteBetterThanIndependentOnes) {
  // A sphere's coverage (alpha) at 64 samples per pixel against the same at 4096: over the edge
  // pixels the RMS error is under half of what 64 independent positions give on average,
  // sqrt(mean p (1 - p) / 64) (measured: 0.47 of it at 16 samples, where the margin is thin).
  const Mesh sphere = icosphere(1.0f, 4);
  ReferenceScene s;
  s.mesh = &sphere;
  s.medium = medium(sphere, glm::vec3(0.0f), glm::vec3(0.5f), 0.0f, 1.0f);
  s.light.kind = Light::Kind::Directional;
  s.camera = frame_bounds(compute_bounds(sphere), 1.0f, {0, 0.2f, 1}, 0.7f);
  ReferenceOptions o;
  o.width = o.height = 32;
  auto pt = build(s, o);
  ASSERT_TRUE(pt);
  Accumulator few(32, 32), many(32, 32);
  ASSERT_TRUE(pt->render(few, 0, 64).ok());
  ASSERT_TRUE(pt->render(many, 0, 4096).ok());
  const Image a = few.image(), b = many.image();
  double err2 = 0, var = 0;
  int edge = 0;
  for (int i = 0; i < 32 * 32; ++i) {
    const double p = b.pixels[size_t(i) * 4 + 3];
    if (p < 0.05 || p > 0.95) continue;
    const double e = a.pixels[size_t(i) * 4 + 3] - p;
    err2 += e * e;
    var += p * (1 - p) / 64;
    ++edge;
  }
  ASSERT_GT(edge, 30);
  EXPECT_LT(std::sqrt(err2 / edge), 0.5 * std::sqrt(var / edge)) << edge << " edge pixels, RMS error "
                                                                   << std::sqrt(err2 / edge);
}

TEST(Scattering, GgxNormalsProjectToTheUnitDiskAndTheBsdfIsReciprocal) {
  for (float a : {0.05f, 0.3f, 1.0f}) {
    // Integral of D(m) cos(theta_m) over the hemisphere is 1.
    double total = 0;
    const int nt = 4000;
    for (int i = 0; i < nt; ++i) {
      const double th = (i + 0.5) / nt * M_PI / 2;
      const glm::vec3 m(float(std::sin(th)), 0.0f, float(std::cos(th)));
      total += pathtrace::ggx_d(m, a) * std::cos(th) * std::sin(th) * (M_PI / 2 / nt) * 2 * M_PI;
    }
    EXPECT_NEAR(total, 1.0, 5e-3) << a;
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int k = 0; k < 200; ++k) {
    glm::vec3 wo = glm::normalize(glm::vec3(u(rng), u(rng), std::abs(u(rng)) + 0.05f));
    glm::vec3 wi = glm::normalize(glm::vec3(u(rng), u(rng), std::abs(u(rng)) + 0.05f));
    const float a = 0.4f;
    // Reflection: f(wo, wi) = f(wi, wo).
    const auto f1 = pathtrace::rough_dielectric_eval(wo, wi, a, 1.0f, 1.5f);
    const auto f2 = pathtrace::rough_dielectric_eval(wi, wo, a, 1.0f, 1.5f);
    EXPECT_NEAR(f1.f_cos / wi.z, f2.f_cos / wo.z, 1e-4f * (1 + f1.f_cos / wi.z));
    // Transmission (radiance form): f(o, i) / eta_o^2 = f(i, o) / eta_i^2.
    const glm::vec3 wt(wi.x, wi.y, -wi.z);
    const auto t1 = pathtrace::rough_dielectric_eval(wo, wt, a, 1.0f, 1.5f);
    const auto t2 = pathtrace::rough_dielectric_eval(-wt, -wo, a, 1.5f, 1.0f);
    EXPECT_NEAR(t1.f_cos / std::abs(wt.z) / 1.0f, t2.f_cos / std::abs(wo.z) / 2.25f, 1e-4f * (1 + t1.f_cos));
  }
  // Sampling: the weights are f/pdf of the same direction, and a lossless interface returns at
  // most the energy it receives (the single-scattering microfacet model loses a little).
  std::uniform_real_distribution<float> v(0, 1);
  for (float a : {0.01f, 0.3f, 0.8f}) {
    const glm::vec3 wo = glm::normalize(glm::vec3(0.5f, 0.1f, 0.7f));
    double energy = 0;
    const int n = 40000;
    for (int i = 0; i < n; ++i) {
      pathtrace::BsdfSample s;
      if (!pathtrace::rough_dielectric_sample(wo, a, 1.0f, 1.5f, v(rng), v(rng), v(rng), s)) continue;
      // Undo the radiance factor for the energy balance.
      energy += s.weight * (s.transmitted ? 2.25 : 1.0);
    }
    energy /= n;
    EXPECT_LE(energy, 1.0 + 1e-3) << a;
    EXPECT_GT(energy, a < 0.5f ? 0.97 : 0.85) << a;
  }
}

// --- the path tracer against closed forms ------------------------------------------------------------

TEST(PathTracer, BeerLambertThroughAnAbsorbingSphereIsExact) {
  const Mesh sphere = icosphere(1.0f, 3);
  const auto env = environment(1.0f);
  ReferenceScene s;
  s.mesh = &sphere;
  s.medium = medium(sphere, glm::vec3(0.0f), {0.3f, 0.9f, 2.0f}, 0.0f, 1.0f);
  s.light.kind = Light::Kind::Environment;
  s.light.environment = &env;
  auto pt = build(s);
  ASSERT_TRUE(pt);
  const float mm = s.medium.size_mm / extent_of(sphere);  // 1
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-0.95f, 0.95f);
  for (int i = 0; i < 200; ++i) {
    const glm::vec3 o(u(rng), u(rng), 5.0f);
    const glm::vec3 d = glm::normalize(glm::vec3(u(rng) * 0.1f, u(rng) * 0.1f, -1.0f));
    const std::vector<double> ts = crossings(sphere, o, d);
    if (ts.size() != 2) continue;
    const double len = (ts[1] - ts[0]) * mm;
    bool hit = false;
    const glm::vec3 L = pt->trace_path(o, d, uint64_t(i), hit);
    ASSERT_TRUE(hit);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(L[c], std::exp(-s.medium.sigma_a[c] * len), 2e-5) << i << " " << c;
  }
}

TEST(ShadingBake, AnAbsorbingSphereSendsOutTheChordsTransmittanceAndAFurnaceOne) {
  // The translucent shading of a surface point is the radiance it sends into a cosine-weighted
  // hemisphere. Index-matched, no scattering, a uniform sky of 1: towards a direction at cosine mu
  // from the normal the point shows the sky through the chord 2 r mu, so the shading is
  // 2 int_0^1 mu exp(-2 sigma_a r mu) dmu = 2 (1 - e^-a (1 + a)) / a^2 with a = 2 sigma_a r
  // (0.5285 at a = 1), within 0.01 on average over 570 points at 64 paths each. Without
  // absorption, however much it scatters, the points send out the sky (the furnace), within 0.01.
  const Mesh sphere = icosphere(1.0f, 4);
  const auto env = environment(1.0f);
  ReferenceScene s;
  s.mesh = &sphere;
  s.medium = medium(sphere, glm::vec3(0.0f), glm::vec3(0.5f), 0.0f, 1.0f);  // size_mm = the extent: r = 1 mm, a = 1
  s.light.kind = Light::Kind::Environment;
  s.light.environment = &env;
  auto pt = build(s);
  ASSERT_TRUE(pt);
  // Face centroids (a vertex of the polyhedron is a cone whose faces dip below the sphere's
  // tangent plane, which shortens grazing chords), with the radial normal.
  std::vector<glm::vec3> points, normals;
  for (size_t t = 0; t < sphere.triangle_count(); t += 9) {
    const glm::vec3 c = (sphere.positions[sphere.indices[3 * t]] + sphere.positions[sphere.indices[3 * t + 1]] +
                         sphere.positions[sphere.indices[3 * t + 2]]) / 3.0f;
    points.push_back(c);
    normals.push_back(glm::normalize(c));
  }
  pathtrace::ShadingBakeOptions so;
  so.samples = 64;
  Result<std::vector<float>> v = pathtrace::translucent_shading(*pt, compute_bounds(sphere).diagonal(), points, normals, so);
  ASSERT_TRUE(v.ok()) << v.error().message;
  const double a1 = 2.0 * double(s.medium.sigma_a.x) * 1.0 * (s.medium.size_mm / extent_of(sphere));
  const double expect = 2.0 * (1.0 - std::exp(-a1) * (1.0 + a1)) / (a1 * a1);
  double mean = 0;
  for (float x : *v) {
    ASSERT_TRUE(std::isfinite(x));
    mean += x / double(v->size());
  }
  EXPECT_NEAR(mean, expect, 0.01) << "a = " << a1;
  so.threads = 1;
  Result<std::vector<float>> one = pathtrace::translucent_shading(*pt, compute_bounds(sphere).diagonal(), points, normals, so);
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(*one, *v);  // the same whatever the thread count
  s.medium = medium(sphere, glm::vec3(3.0f), glm::vec3(0.0f), 0.5f, 1.0f);
  auto furnace = build(s);
  ASSERT_TRUE(furnace);
  so.samples = 16;
  Result<std::vector<float>> f = pathtrace::translucent_shading(*furnace, compute_bounds(sphere).diagonal(), points, normals, so);
  ASSERT_TRUE(f.ok());
  double furnace_mean = 0;
  for (float x : *f) {
    ASSERT_TRUE(std::isfinite(x));
    furnace_mean += x / double(f->size());
  }
  EXPECT_NEAR(furnace_mean, 1.0, 0.01);  // roulette and the spectral weights make each path noisy, not biased
  EXPECT_FALSE(pathtrace::translucent_shading(*pt, 0.0f, points, normals, so).ok());
}

TEST(PathTracer, APrintedTextureFiltersLightOncePerEntryAndExit) {
  // A clear, index-matched sphere printed with a uniform texture of sRGB value 0.6 in a uniform
  // environment: every camera path crosses the pigment twice, so each pixel is the texture's
  // linear albedo exactly.
  Mesh sphere = icosphere(1.0f, 2);
  sphere.uvs.assign(sphere.positions.size(), glm::vec2(0.5f));
  const Image texture(4, 4, 3, 0.6f);
  const auto env = environment(1.0f);
  ReferenceScene s;
  s.mesh = &sphere;
  s.texture = &texture;
  s.medium = medium(sphere, glm::vec3(0.0f), glm::vec3(0.0f), 0.0f, 1.0f);
  s.light.kind = Light::Kind::Environment;
  s.light.environment = &env;
  s.camera = frame_bounds(compute_bounds(sphere), 1.0f, {0, 0, 1}, 1.3f);
  ReferenceOptions o;
  o.width = o.height = 16;
  auto pt = build(s, o);
  ASSERT_TRUE(pt);
  Accumulator acc(16, 16);
  ASSERT_TRUE(pt->render(acc, 0, 4).ok());
  const double albedo = std::pow((0.6 + 0.055) / 1.055, 2.4);  // the sRGB decoding of 0.6
  const std::vector<double> v = covered(acc.image(), 1);
  ASSERT_GT(v.size(), 20u);
  for (double x : v) EXPECT_NEAR(x, albedo, 1e-5);
  // Without UVs a texture is refused.
  Mesh bare = icosphere(1.0f, 1);
  s.mesh = &bare;
  EXPECT_FALSE(PathTracer::build(s, o, "bare").ok());
}

TEST(PathTracer, WhiteFurnaceEveryPixelEqualsTheEnvironment) {
  const Mesh sphere = icosphere(1.0f, 3);
  const auto env = environment(1.0f);
  for (float g : {0.0f, 0.8f}) {
    const std::vector<double> lum =
        covered(render_in_furnace(sphere, medium(sphere, glm::vec3(3.0f), glm::vec3(0.0f), g, 1.0f), env, 24, 64), -1);
    ASSERT_GT(lum.size(), 50u);
    const Stats st = stats(lum);
    EXPECT_NEAR(st.mean, 1.0, 4 * st.se + 1e-3) << "g " << g;
    EXPECT_LT(st.se, 0.02);
  }
}

TEST(PathTracer, ASmoothDielectricWithoutAbsorptionKeepsTheEnergy) {
  const Mesh sphere = icosphere(1.0f, 3);
  const auto env = environment(1.0f);
  for (float ior : {1.5f, 2.5f}) {
    // Clear glass: every path only reflects and refracts, so every pixel is exactly 1.
    const Image glass = render_in_furnace(sphere, medium(sphere, glm::vec3(0.0f), glm::vec3(0.0f), 0.0f, ior), env, 16, 8);
    for (int c = 0; c < 3; ++c) {
      const std::vector<double> v = covered(glass, c);
      ASSERT_GT(v.size(), 20u);
      for (double x : v) EXPECT_NEAR(x, 1.0, 1e-4) << ior;
    }
    // A scattering, non-absorbing medium inside the same boundary: energy kept on average.
    const std::vector<double> lum =
        covered(render_in_furnace(sphere, medium(sphere, glm::vec3(2.0f), glm::vec3(0.0f), 0.0f, ior), env, 16, 64), 1);
    const Stats st = stats(lum);
    EXPECT_NEAR(st.mean, 1.0, 4 * st.se + 1e-3) << ior;
  }
}

// A rough dielectric sphere whose inside absorbs everything, under a lamp of small radius: each
// point sends back only what its surface reflects once, E F(o.h) D(h) G2(o, l) / (4 n.o) (Walter
// et al. 2007's microfacet BRDF times n.l E), written out from the papers' formulas in
// test::microfacet_lamp_reflection (the translucent shader's test uses it too). Lamps
// in front, beside and behind (the rim glint of a back-lit booth), points from the centre to 80
// degrees from the view.
TEST(PathTracer, ARoughSurfaceReflectsALampAsTheMicrofacetModelSays) {
  const Mesh sphere = icosphere(1.0f, 6);
  const float alpha = 0.3f, ior = 1.5f;
  for (const glm::vec3 lamp : {glm::vec3(0.3f, 0.4f, 1.0f), glm::vec3(1.0f, 0.3f, 0.2f), glm::vec3(-0.45f, 0.5f, -0.75f)}) {
    ReferenceScene s;
    s.mesh = &sphere;
    s.medium = medium(sphere, glm::vec3(0.0f), glm::vec3(2000.0f), 0.0f, ior, alpha);
    s.light.kind = Light::Kind::Directional;
    s.light.direction = glm::normalize(lamp);
    s.light.radius_deg = 0.25f;
    s.light.irradiance = glm::vec3(3.14159265f);
    auto pt = build(s);
    ASSERT_TRUE(pt);
    const glm::dvec3 l = glm::normalize(glm::dvec3(lamp)), wo(0, 0, 1);
    int tested = 0;
    for (int i = 0; i < 2000 && tested < 8; ++i) {
      // Points on the visible hemisphere at 0..80 degrees from the view, lit by the lamp.
      const double theta = (0.05 + 0.95 * ((i * 7) % 41) / 41.0) * 80.0 * 3.14159265358979 / 180.0;
      const double phi = i * 2.399963;
      const glm::dvec3 n(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
      if (glm::dot(n, l) < 0.15) continue;
      const double expected = test::microfacet_lamp_reflection(n, l, wo, ior, alpha);
      std::vector<double> v;
      for (int k = 0; k < 6000; ++k) {
        bool hit = false;
        const glm::vec3 L = pt->trace_path(glm::vec3(n * 1.0001 + wo * 3.0), glm::vec3(-wo), uint64_t(i * 100000 + k), hit);
        v.push_back(L.y);
      }
      const Stats st = stats(v);
      EXPECT_NEAR(st.mean, expected, 4 * st.se + 0.02 * expected)
          << "lamp " << lamp.x << "," << lamp.y << "," << lamp.z << " at " << theta * 57.2958 << " deg";
      ++tested;
    }
    EXPECT_GE(tested, 4);
  }
}

TEST(PathTracer, ThinSlabMatchesTheSingleScatteringLimit) {
  const float d = 0.2f;
  const Mesh slab = box({-20, -20, 0}, {20, 20, d});
  for (float g : {0.0f, 0.6f}) {
    ReferenceScene s;
    s.mesh = &slab;
    const float sig_s = 0.05f, sig_a = 0.02f;
    s.medium = medium(slab, glm::vec3(sig_s), glm::vec3(sig_a), g, 1.0f);
    s.light.kind = Light::Kind::Directional;
    s.light.direction = {0, 0, -1};  // the lamp is behind the slab
    s.light.radius_deg = 0.2f;
    s.light.irradiance = glm::vec3(1.0f);
    const float theta = 0.5f;  // radians from the normal, on the viewer's side
    const glm::vec3 to_eye(std::sin(theta), 0.0f, std::cos(theta));
    const double mu = std::cos(theta), st = sig_s + sig_a;
    const double p = pathtrace::hg_phase(float(glm::dot(glm::vec3(0, 0, 1), to_eye)), g);
    // L = sigma_s p E e^{-st d} (e^{st d (mu - 1) / mu} - 1) / (st (mu - 1))
    const double single = sig_s * p * std::exp(-st * d) * (std::exp(st * d * (mu - 1) / mu) - 1) / (st * (mu - 1));
    for (int orders : {1, -1}) {
      ReferenceOptions o;
      o.physics.max_scatter = orders;
      auto pt = build(s, o);
      ASSERT_TRUE(pt);
      std::vector<double> v;
      std::mt19937 rng(5);
      std::uniform_real_distribution<float> u(-2, 2);
      for (int i = 0; i < 100000; ++i) {
        bool hit = false;
        const glm::vec3 L = pt->trace_path(glm::vec3(u(rng), u(rng), 0.0f) + 3.0f * to_eye, -to_eye, uint64_t(i), hit);
        v.push_back(L.g);
      }
      const Stats sv = stats(v);
      if (orders == 1)
        EXPECT_NEAR(sv.mean, single, 4 * sv.se) << "g " << g;
      else  // all orders at optical thickness 0.014: within 3 % of single scattering
        EXPECT_NEAR(sv.mean, single, 0.03 * single + 4 * sv.se) << "g " << g;
    }
  }
}

// Chandrasekhar's H-function for isotropic scattering of albedo w, by fixed-point iteration on
// a Gauss-Legendre rule (64 nodes on [0, 1]).
double chandrasekhar_h(double w, double mu) {
  const int n = 64;
  std::vector<double> x(n), wt(n);
  for (int i = 0; i < n; ++i) {  // Legendre roots by Newton's method, mapped to [0, 1]
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    x[size_t(i)] = 0.5 * (1 - z);
    wt[size_t(i)] = 1.0 / ((1 - z * z) * dp * dp);  // 2 / ((1 - z^2) P'^2), halved for [0, 1]
  }
  std::vector<double> h(n, 1.0);
  // Below w = 1 the second form, 1 / H(mu) = sqrt(1 - w) + (w / 2) int mu' H(mu') / (mu + mu') dmu',
  // converges fast; for conservative scattering only the first, H(mu) = 1 / (1 - (w / 2) mu
  // int H(mu') / (mu + mu') dmu'), converges to the right root (slowly).
  auto eval = [&](double m) {
    double s = 0;
    if (w >= 1.0) {
      for (int j = 0; j < n; ++j) s += wt[size_t(j)] * h[size_t(j)] / (m + x[size_t(j)]);
      return 1.0 / (1.0 - 0.5 * w * m * s);
    }
    for (int j = 0; j < n; ++j) s += wt[size_t(j)] * x[size_t(j)] * h[size_t(j)] / (m + x[size_t(j)]);
    return 1.0 / (std::sqrt(1.0 - w) + 0.5 * w * s);
  };
  for (int it = 0; it < (w >= 1.0 ? 4000 : 300); ++it) {
    std::vector<double> nh(n);
    for (int i = 0; i < n; ++i) nh[size_t(i)] = eval(x[size_t(i)]);
    h = nh;
  }
  return eval(mu);
}

TEST(PathTracer, SemiInfiniteIsotropicMediumReflectsAsChandrasekharSays) {
  // The solver first reproduces Chandrasekhar's table (Radiative Transfer, 1960): H(1) = 2.9078
  // for conservative scattering.
  EXPECT_NEAR(chandrasekhar_h(1.0, 1.0), 2.9078, 3e-3);
  // Under a uniform sky, the radiance seen along the normal is the directional-hemispherical
  // reflectance for normal incidence (reciprocity): R(1) = 1 - H(1) sqrt(1 - w).
  const Mesh half = box({-1000, -2000, -1000}, {1000, 0, 1000});
  const auto sky = environment(1.0f, true);
  for (double w : {0.5, 0.9, 0.99}) {
    ReferenceScene s;
    s.mesh = &half;
    s.medium = medium(half, glm::vec3(float(w)), glm::vec3(float(1 - w)), 0.0f, 1.0f);
    s.light.kind = Light::Kind::Environment;
    s.light.environment = &sky;
    auto pt = build(s);
    ASSERT_TRUE(pt);
    std::vector<double> v;
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int i = 0; i < 40000; ++i) {
      bool hit = false;
      v.push_back(pt->trace_path({u(rng), 1.0f, u(rng)}, {0, -1, 0}, uint64_t(i), hit).g);
    }
    const Stats st = stats(v);
    const double expected = 1.0 - chandrasekhar_h(w, 1.0) * std::sqrt(1.0 - w);
    {  // the same with single scattering only
      ReferenceOptions o1;
      o1.physics.max_scatter = 1;
      auto p1 = build(s, o1);
      std::vector<double> v1;
      for (int i = 0; i < 100000; ++i) {
        bool hit = false;
        v1.push_back(p1->trace_path({u(rng), 1.0f, u(rng)}, {0, -1, 0}, uint64_t(i), hit).g);
      }
      const Stats s1 = stats(v1);
      // Single scattering alone has a closed form: (w / 2)(1 - ln 2).
      EXPECT_NEAR(s1.mean, 0.5 * w * (1 - std::log(2.0)), 4 * s1.se) << "albedo " << w;
    }
    EXPECT_NEAR(st.mean, expected, 4 * st.se + 2e-3) << "albedo " << w << " expected " << expected;
  }
}

// --- hard cases, determinism, refusals -----------------------------------------------------------

bool all_finite(const Image& img) {
  for (float v : img.pixels)
    if (!std::isfinite(v) || v < 0.0f) return false;
  return true;
}

TEST(PathTracer, HardCasesStayFinite) {
  Mesh sphere = icosphere(1.0f, 2);
  // A zero-area triangle: one corner moved onto the middle of the opposite edge (the topology
  // stays closed).
  sphere.positions[sphere.indices[2]] = 0.5f * (sphere.positions[sphere.indices[0]] + sphere.positions[sphere.indices[1]]);
  const auto env = environment(1.0f);
  struct Case {
    glm::vec3 ss, sa;
    float g, ior, rough;
  } cases[] = {{glm::vec3(2), glm::vec3(0.1f), 0.9999f, 1.5f, 0.0f},  {glm::vec3(2), glm::vec3(0.1f), -0.9999f, 1.5f, 0.3f},
               {glm::vec3(1e-9f), glm::vec3(1e-9f), 0.0f, 1.0f, 0.0f}, {glm::vec3(1e4f), glm::vec3(10.0f), 0.0f, 1.5f, 0.2f},
               {glm::vec3(1e4f), glm::vec3(1e4f), 0.5f, 2.5f, 0.0f},  {glm::vec3(1), glm::vec3(0.1f), 0.3f, 2.5f, 1.0f},
               {glm::vec3(1), glm::vec3(0.1f), 0.3f, 1.0f, 0.5f},     {glm::vec3(0), glm::vec3(0), 0.0f, 1.0f, 0.0f}};
  for (const Case& c : cases) {
    for (bool directional : {false, true}) {
      ReferenceScene s;
      s.mesh = &sphere;
      s.medium = medium(sphere, c.ss, c.sa, c.g, c.ior, c.rough);
      s.light.kind = directional ? Light::Kind::Directional : Light::Kind::Environment;
      s.light.environment = &env;
      s.light.direction = {0.3f, 1.0f, -0.5f};
      s.camera = frame_bounds(compute_bounds(sphere), 1.0f, {0, 0, 1}, 1.1f);
      ReferenceOptions o;
      o.width = o.height = 12;
      o.max_events = 20000;
      auto pt = build(s, o);
      ASSERT_TRUE(pt);
      Accumulator acc(12, 12);
      ASSERT_TRUE(pt->render(acc, 0, 2).ok());
      EXPECT_TRUE(all_finite(acc.image())) << c.g << " " << c.ior << " " << c.ss.x;
      EXPECT_TRUE(std::isfinite(acc.noise()));
      // Grazing rays and rays that start on the boundary.
      bool hit;
      for (const auto& [o2, d2] : std::initializer_list<std::pair<glm::vec3, glm::vec3>>{
               {{1.0f, 0.0f, 5.0f}, {0, 0, -1}}, {{0.99999f, 0.0f, 5.0f}, {0, 0, -1}},
               {sphere.positions[5], -sphere.normals[5]}, {sphere.positions[5], sphere.normals[5]},
               {sphere.positions[7], glm::normalize(glm::cross(sphere.normals[7], glm::vec3(0, 1, 0)))}}) {
        const glm::vec3 L = pt->trace_path(o2, d2, 3, hit);
        for (int k = 0; k < 3; ++k) EXPECT_TRUE(std::isfinite(L[k]) && L[k] >= 0.0f);
      }
    }
  }
}

TEST(PathTracer, TheGuidedLampConnectionChangesOnlyTheNoise) {
  // A rough dielectric sphere of a scattering medium under a top lamp: the mean over the object
  // with and without the guided connection agree within four standard errors, and the guided
  // render is the less noisy at equal samples.
  const Mesh sphere = icosphere(1.0f, 3);
  ReferenceScene s;
  s.mesh = &sphere;
  s.medium = medium(sphere, {2.0f, 1.5f, 1.0f}, glm::vec3(0.05f), 0.3f, 1.5f, 0.25f);
  s.medium.size_mm = 10.0f;
  s.light.kind = Light::Kind::Directional;
  s.light.direction = {0.2f, 1.0f, 0.3f};
  s.light.radius_deg = 2.0f;
  s.camera = frame_bounds(compute_bounds(sphere), 1.0f, {0, 0.3f, 1}, 0.7f);
  double mean[2], se[2], noise[2];
  for (int guided = 0; guided < 2; ++guided) {
    ReferenceOptions o;
    o.guide = guided == 1;
    o.seed = 5 + uint64_t(guided);
    const ObjectRender r = render_object(s, o, 20, 256);
    ASSERT_GT(r.pixels, 100u);
    mean[guided] = r.mean;
    noise[guided] = r.noise;
    se[guided] = r.noise / std::sqrt(double(r.pixels));
  }
  EXPECT_NEAR(mean[0], mean[1], 4 * std::hypot(se[0], se[1])) << "unguided " << mean[0] << " guided " << mean[1];
  EXPECT_LT(noise[1], noise[0]);
}

TEST(PathTracer, TheGuidedConnectionFromInnerReflectionsChangesOnlyTheNoise) {
  // Ketchup's case (README): the default scene at 100 mm in ketchup, weakly scattering behind a
  // rough boundary of ior 1.3 (whose transmission lobe is narrow), lit from the camera. Paths that
  // reflect off the inside of a face turned from the lamp and then leave towards it are found by
  // the connection from the reflection too. Over four seeds each (the noise of one render is
  // heavy-tailed: these are the rare bright samples), the means agree within four standard errors
  // and the pooled variance falls by more than a fifth (0.41 of it with these seeds).
  const Mesh mesh = make_default_scene({.subdivisions = 5});
  ReferenceScene s;
  s.mesh = &mesh;
  s.medium = medium(mesh, {0.18f, 0.07f, 0.03f}, {0.061f, 0.97f, 1.45f}, 0.0f, 1.3f, 0.2f);
  s.medium.size_mm = 100.0f;
  s.camera = frame_bounds(compute_bounds(mesh), 1.0f);
  s.light.kind = Light::Kind::Directional;
  s.light.direction = glm::normalize(s.camera.eye - s.camera.target);
  s.light.radius_deg = 1.0f;
  double mean[2] = {0, 0}, var[2] = {0, 0};
  for (int with = 0; with < 2; ++with)
    for (uint64_t seed : {11u, 21u, 31u, 41u}) {
      ReferenceOptions o;
      o.guide_reflections = with == 1;
      o.seed = seed + uint64_t(with);
      const ObjectRender r = render_object(s, o, 48, 128);
      ASSERT_GT(r.pixels, 250u);
      mean[with] += r.mean / 4.0;
      // The squared standard error of this render's mean over the object, pooled over the seeds.
      var[with] += r.noise * r.noise / double(r.pixels) / 16.0;
    }
  EXPECT_NEAR(mean[0], mean[1], 4 * std::sqrt(var[0] + var[1])) << "without " << mean[0] << " with " << mean[1];
  EXPECT_LT(var[1], 0.8 * var[0]) << "without " << var[0] << " with " << var[1];
}

TEST(Effects, OnlyWhatTheSceneHasIsListedAndWhatDoesNothingIsLeftOut) {
  const Mesh sphere = icosphere(1.0f, 2);
  ReferenceScene s;
  s.mesh = &sphere;
  s.light.kind = Light::Kind::Directional;
  s.light.direction = {0.3f, 1.0f, 0.2f};
  s.light.radius_deg = 3.0f;
  s.camera = frame_bounds(compute_bounds(sphere), 1.0f, {0, 0.2f, 1}, 0.7f);
  auto names = [&]() {
    std::set<std::string> n;
    for (const auto& e : pathtrace::scene_effects(s)) n.insert(e.name);
    return n;
  };
  // An absorbing, index-matched, isotropic medium under a lamp: no orders, boundary, anisotropy
  // or environment to leave out.
  s.medium = medium(sphere, glm::vec3(0.0f), glm::vec3(0.5f), 0.0f, 1.0f);
  EXPECT_EQ(names(), (std::set<std::string>{"shadows", "interreflection"}));
  s.medium = medium(sphere, glm::vec3(3.0f), glm::vec3(0.05f), 0.5f, 1.5f, 0.3f);
  s.medium.size_mm = 4.0f;
  EXPECT_EQ(names().size(), 7u);  // 1, 2, 4 orders, boundary, anisotropy, shadows, interreflection

  // A convex sphere neither shadows nor meets itself: those two contribute nothing (the same
  // random streams give the same image), while cutting the scattering at one event does.
  ReferenceOptions o;
  o.width = o.height = 16;
  Result<pathtrace::EffectReport> rep = pathtrace::measure_effects(s, o, 16, "sphere");
  ASSERT_TRUE(rep.ok()) << rep.error().message;
  EXPECT_GT(rep->noise_floor, 0.0);
  std::map<std::string, double> c;
  for (const auto& e : rep->effects) c[e.name] = e.contribution;
  EXPECT_EQ(c["shadows"], 0.0);
  EXPECT_EQ(c["interreflection"], 0.0);
  EXPECT_GT(c["scattering beyond 1"], 0.2);
  const pathtrace::Physics p = pathtrace::choose_physics(*rep, 0.01);
  EXPECT_FALSE(p.shadows);
  EXPECT_FALSE(p.interreflection);
  EXPECT_TRUE(p.boundary);
  EXPECT_EQ(p.max_scatter, -1);
  // Parsing the explicit list.
  Result<pathtrace::Physics> q = pathtrace::parse_physics("orders=2,no-shadows,no-environment-detail");
  ASSERT_TRUE(q.ok());
  EXPECT_EQ(q->max_scatter, 2);
  EXPECT_FALSE(q->shadows);
  EXPECT_FALSE(q->environment_detail);
  EXPECT_TRUE(q->boundary);
  EXPECT_FALSE(pathtrace::parse_physics("no-gravity").ok());
}

TEST(PathTracer, SameImageWhateverTheThreadCount) {
  const Mesh sphere = icosphere(1.0f, 2);
  const auto env = environment(1.0f);
  ReferenceScene s;
  s.mesh = &sphere;
  s.medium = medium(sphere, {2, 1, 0.5f}, {0.1f, 0.2f, 0.3f}, 0.4f, 1.4f, 0.2f);
  s.light.kind = Light::Kind::Environment;
  s.light.environment = &env;
  s.camera = frame_bounds(compute_bounds(sphere), 1.0f, {0.2f, 0.3f, 1}, 1.2f);
  Image images[2];
  for (int t = 1; t <= 2; ++t) {
    ReferenceOptions o;
    o.width = o.height = 20;
    o.threads = t;
    auto pt = build(s, o);
    ASSERT_TRUE(pt);
    Accumulator acc(20, 20);
    ASSERT_TRUE(pt->render(acc, 0, 3).ok());
    ASSERT_TRUE(pt->render(acc, 3, 2).ok());  // in two passes
    images[t - 1] = acc.image();
  }
  EXPECT_EQ(images[0].pixels, images[1].pixels);
}

TEST(PathTracer, RefusesAnOpenMeshNamingItsBoundaryEdges) {
  Mesh sphere = icosphere(1.0f, 1);
  sphere.indices.resize(sphere.indices.size() - 3);  // one triangle gone
  sphere.submeshes[0].index_count -= 3;
  ReferenceScene s;
  s.mesh = &sphere;
  auto r = PathTracer::build(s, {}, "open.obj");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, Error::Kind::BadInput);
  EXPECT_NE(r.error().message.find("open.obj"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("3 boundary edges"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("between vertices"), std::string::npos) << r.error().message;
}

TEST(PathTracer, ACancelledRenderLeavesTheSumsAsTheyWere) {
  const Mesh sphere = icosphere(1.0f, 2);
  const auto env = environment(1.0f);
  ReferenceScene s;
  s.mesh = &sphere;
  s.medium = medium(sphere, glm::vec3(1), glm::vec3(0.1f), 0.0f, 1.3f);
  s.light.kind = Light::Kind::Environment;
  s.light.environment = &env;
  s.camera = frame_bounds(compute_bounds(sphere), 1.0f);
  ReferenceOptions o;
  o.width = o.height = 16;
  auto pt = build(s, o);
  ASSERT_TRUE(pt);
  Accumulator acc(16, 16);
  ASSERT_TRUE(pt->render(acc, 0, 2).ok());
  const Image before = acc.image();
  std::atomic<bool> cancel{true};
  pathtrace::Control ctl;
  ctl.cancel = &cancel;
  EXPECT_FALSE(pt->render(acc, 2, 4, ctl).ok());
  EXPECT_EQ(acc.samples, 2);
  EXPECT_EQ(acc.image().pixels, before.pixels);
}

TEST(MediumFile, ParsesPresetsAndRefusesImpossibleMedia) {
  const test::TempDir dir;
  test::write_file(dir / "ok.toml", "[medium]\npreset = \"skin1\"\nroughness = 0.2\nsize_mm = 40\n");
  Result<StimulusSpec> ok = load_stimulus(dir / "ok.toml");
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  ASSERT_TRUE(ok->medium.has_value());
  EXPECT_FLOAT_EQ(ok->medium->sigma_a.z, 0.48f);  // Jensen et al. 2001: skin1 sigma_a (blue)
  EXPECT_FLOAT_EQ(ok->medium->roughness, 0.2f);
  EXPECT_FLOAT_EQ(ok->medium->size_mm, 40.0f);
  struct Bad {
    const char* text;
    const char* key;
  } bad[] = {{"[medium]\nsigma_s = [1, -0.5, 1]\n", "medium.sigma_s"},
             {"[medium]\ng = 1.0\n", "medium.g"},
             {"[medium]\ng = -1.0\n", "medium.g"},
             {"[medium]\nior = 0.9\n", "medium.ior"},
             {"[medium]\npreset = \"jelly\"\n", "medium.preset"},
             {"[medium]\nsigma = 3\n", "medium.sigma"},
             {"[lighting]\nlamp_radius_deg = 0\n", "lighting.lamp_radius_deg"}};
  for (const Bad& b : bad) {
    test::write_file(dir / "bad.toml", std::string("\n") + b.text);
    Result<StimulusSpec> r = load_stimulus(dir / "bad.toml");
    ASSERT_FALSE(r.ok()) << b.text;
    EXPECT_NE(r.error().message.find("bad.toml:"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(b.key), std::string::npos) << r.error().message;
  }
}

// --- comparison and fitting ------------------------------------------------------------------------

TEST(Compare, BestScaleAndCuesOnKnownImages) {
  Image r(32, 24, 4, 0.0f), x(32, 24, 4, 0.0f);
  for (int y = 4; y < 20; ++y)
    for (int xx = 6; xx < 26; ++xx) {
      const float v = 0.2f + 0.03f * float(xx);
      for (int c = 0; c < 3; ++c) {
        r.at(xx, y, c) = v;
        x.at(xx, y, c) = 0.5f * v;  // the same picture at half the exposure
      }
      r.at(xx, y, 3) = x.at(xx, y, 3) = 1.0f;
    }
  Result<pathtrace::Comparison> c = pathtrace::compare_images(r, x);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c->scale, 2.0, 1e-6);
  EXPECT_NEAR(c->relative_rmse, 0.0, 1e-6);
  // Without the scale, half the exposure is half the signal missing: |x - r| / |r| = 0.5 exactly.
  EXPECT_NEAR(c->unscaled_relative_rmse, 0.5, 1e-6);
  EXPECT_NEAR(pathtrace::scaled_error(r, x).unscaled_relative_rmse, 0.5, 1e-6);
  EXPECT_NEAR(pathtrace::scaled_error(r, r).unscaled_relative_rmse, 0.0, 1e-6);
  EXPECT_NEAR(c->display_rmse, 0.0, 1e-5);  // after the scale the two show the same
  {
    // A white reference against an image black in half its pixels: the best scale is 1, and
    // the displays differ by 1 (white against black) in half the pixels: RMS sqrt(1/2).
    Image white(8, 8, 4, 1.0f), half(8, 8, 4, 1.0f);
    for (int y = 0; y < 8; ++y)
      for (int xx = 0; xx < 4; ++xx)
        for (int k = 0; k < 3; ++k) half.at(xx, y, k) = 0.0f;
    Result<pathtrace::Comparison> h = pathtrace::compare_images(white, half);
    ASSERT_TRUE(h.ok());
    EXPECT_NEAR(h->scale, 1.0, 1e-9);
    EXPECT_NEAR(h->display_rmse, std::sqrt(0.5), 1e-6);
  }
  EXPECT_NEAR(c->shading_pattern_index, 0.0, 1e-9);
  EXPECT_NEAR(c->michelson_approx, c->michelson_reference, 1e-6);
  EXPECT_NEAR(c->edge_rmse, 0.0, 1e-6);
  EXPECT_DOUBLE_EQ(c->silhouette_iou, 1.0);
  // The object shifted right by 4 of its 20 columns: 16 x 16 shared of 24 x 16 covered.
  Image shifted(32, 24, 4, 0.0f);
  for (int y = 4; y < 20; ++y)
    for (int xx = 10; xx < 30; ++xx)
      for (int k = 0; k < 4; ++k) shifted.at(xx, y, k) = 1.0f;
  Result<pathtrace::Comparison> cs = pathtrace::compare_images(r, shifted);
  ASSERT_TRUE(cs.ok());
  EXPECT_NEAR(cs->silhouette_iou, 16.0 / 24.0, 1e-12);
  // A constant image against the ramp: RMSE after the best scale is the ramp's own spread.
  double mean = 0, sq = 0, n = 0;
  for (int xx = 6; xx < 26; ++xx) {
    const double v = 0.2 + 0.03 * xx;
    mean += v;
    sq += v * v;
    ++n;
  }
  for (int y = 4; y < 20; ++y)
    for (int xx = 6; xx < 26; ++xx)
      for (int k = 0; k < 3; ++k) x.at(xx, y, k) = 1.0f;
  const pathtrace::ScaledError e = pathtrace::scaled_error(r, x);
  mean /= n;
  EXPECT_NEAR(e.scale, mean, 1e-6);
  EXPECT_NEAR(e.rmse, std::sqrt(sq / n - mean * mean), 1e-6);
  EXPECT_NEAR(e.relative_rmse, e.rmse / std::sqrt(sq / n), 1e-6);  // the image holds floats
}

TEST(Fit, RecoversAShaderImageUpToItsExposure) {
  auto ctx = create_offscreen_context();
  ASSERT_TRUE(ctx.ok()) << ctx.error().message;
  StimulusRenderer renderer;
  const Mesh mesh = make_default_scene({.subdivisions = 4});
  for (ward::Mode mode : {ward::Mode::Reversed, ward::Mode::Opaque}) {
    StimulusScene truth;
    truth.mesh = &mesh;
    truth.lighting.preset = LightingPreset::Top;
    truth.camera = frame_bounds(compute_bounds(mesh), 4.0f / 3.0f);
    truth.material = {0.5f, 0.15f, 0.25f, 0.3f, 1.4f, 0.1f, glm::vec3(1.0f), mode};
    truth.effects_override = Effects{}.with(Effects::ReversedDiffuse, mode == ward::Mode::Reversed)
                                 .with(Effects::Specular).with(Effects::Ambient);
    Result<RenderOutput> g = renderer.render(truth, {96, 72}, true);
    ASSERT_TRUE(g.ok()) << g.error().message;
    const Image reference = shade_gbuffer(*g, truth);
    StimulusScene start = truth;
    start.material = ward::Material{};
    start.material.mode = mode;
    Result<pathtrace::FitResult> r = pathtrace::fit_shader(reference, *g, start);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_GT(r->error_start, 0.05);
    EXPECT_LT(r->error_fitted, 0.01) << r->stopped;
    EXPECT_LE(r->evaluations, 400);
  }
}

TEST(Fit, RecoversTheTranslucentModeFromTheImageTheGpuDrewWith4SamplesPerPixel) {
  // The translucent mode's image as a stimulus gets it (the GPU, 2 x 2 samples per pixel, box
  // filtered), with a rough boundary and a back share away from the defaults: fitted from the
  // defaults over a G-buffer at twice the size, the twin's image comes within 1 % (relative RMSE
  // after the scale), and the boundary's roughness, which decides where the back lamp's glint
  // lies, within 0.03 of the truth.
  auto ctx = create_offscreen_context();
  ASSERT_TRUE(ctx.ok()) << ctx.error().message;
  StimulusRenderer renderer;
  StimulusSpec spec;
  spec.material.mode = ward::Mode::Translucent;
  spec.lighting = LightingPreset::Back;
  spec.material.rho_d = 0.6f;
  spec.material.incident = 1.3f;
  spec.boundary_roughness = 0.25f;
  spec.back_share = 0.7f;
  Result<LoadedStimulus> stim = load_stimulus_files(spec);
  ASSERT_TRUE(stim.ok()) << stim.error().message;
  StimulusScene truth = stim->scene();
  EXPECT_FLOAT_EQ(truth.translucency.boundary.roughness, 0.25f);
  EXPECT_FLOAT_EQ(truth.translucency.back_share, 0.7f);
  truth.effects_override = effects_for(truth.material, truth.lighting, false).with(Effects::Ambient);
  truth.pixel_samples = 4;
  const RenderSize size{96, 72};
  Result<RenderOutput> ref = renderer.render(truth, size);
  ASSERT_TRUE(ref.ok()) << ref.error().message;
  StimulusScene start = truth;
  start.material = ward::Material{};
  start.material.mode = ward::Mode::Translucent;
  start.translucency.boundary.roughness = 0.05f;
  start.translucency.back_share = 0.5f;
  start.pixel_samples = 1;
  Result<RenderOutput> g = renderer.render(start, {size.width * 2, size.height * 2}, true);
  ASSERT_TRUE(g.ok()) << g.error().message;
  Result<pathtrace::FitResult> r = pathtrace::fit_shader(ref->color, *g, start);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_GT(r->error_start, 0.05);
  EXPECT_LT(r->error_fitted, 0.01) << r->stopped;
  EXPECT_NEAR(r->fitted_medium.boundary.roughness, 0.25f, 0.03f);
  EXPECT_EQ(r->fitted.mode, ward::Mode::Translucent);
  // A G-buffer that is not a whole multiple of the reference's size is refused.
  Result<RenderOutput> odd = renderer.render(start, {size.width * 2 + 1, size.height * 2}, true);
  ASSERT_TRUE(odd.ok());
  EXPECT_FALSE(pathtrace::fit_shader(ref->color, *odd, start).ok());
}

TEST(StimulusFile, WrittenSpecReadsBackTheSame) {
  const test::TempDir dir;
  StimulusSpec s;
  s.name = "round \"trip\"";
  s.material = {0.31f, 0.07f, 0.2f, 0.15f, 1.3f, 0.02f, glm::vec3(0.9f, 0.5f, 0.25f), ward::Mode::Opaque};
  s.lighting = LightingPreset::Back;
  s.lamp_radius_deg = 2.5f;
  s.azimuth_deg = -35;
  s.width = 321;
  s.exposure = -0.75f;
  s.medium = medium_preset("ketchup").value();
  s.medium->g = 0.45f;
  s.back_share = 0.3f;
  s.boundary_roughness = 0.12f;
  test::write_file(dir / "s.toml", stimulus_to_toml(s));
  Result<StimulusSpec> r = load_stimulus(dir / "s.toml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->name, s.name);
  EXPECT_EQ(r->material.mode, ward::Mode::Opaque);
  EXPECT_FLOAT_EQ(r->material.rho_d, 0.31f);
  EXPECT_FLOAT_EQ(r->material.incident, 1.3f);
  EXPECT_FLOAT_EQ(r->material.base_color.z, 0.25f);
  EXPECT_EQ(r->lighting, LightingPreset::Back);
  EXPECT_FLOAT_EQ(r->lamp_radius_deg, 2.5f);
  EXPECT_FLOAT_EQ(r->azimuth_deg, -35.0f);
  EXPECT_EQ(r->width, 321);
  EXPECT_FLOAT_EQ(r->exposure, -0.75f);
  ASSERT_TRUE(r->medium.has_value());
  EXPECT_FLOAT_EQ(r->medium->sigma_a.y, 0.97f);
  EXPECT_FLOAT_EQ(r->medium->g, 0.45f);
  EXPECT_FLOAT_EQ(r->medium->roughness, kPresetRoughness);
  EXPECT_FLOAT_EQ(r->back_share, 0.3f);
  ASSERT_TRUE(r->boundary_roughness.has_value());
  EXPECT_FLOAT_EQ(*r->boundary_roughness, 0.12f);
  // Unset, the boundary is drawn with the medium's roughness.
  s.boundary_roughness.reset();
  test::write_file(dir / "s.toml", stimulus_to_toml(s));
  r = load_stimulus(dir / "s.toml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->boundary_roughness.has_value());
  // Out of range: refused, naming the key.
  test::write_file(dir / "bad.toml", "[material]\nmode = \"translucent\"\nback_share = 1.5\n");
  Result<StimulusSpec> bad = load_stimulus(dir / "bad.toml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("material.back_share"), std::string::npos) << bad.error().message;
}

}  // namespace
}  // namespace lucent
