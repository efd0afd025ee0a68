// The AO integrator (Eq. 1) against closed-form answers, within three standard errors of the
// estimator at the chosen sample count.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "bake/ao_integrator.h"
#include "core/default_scene.h"
#include "test_support.h"

namespace lucent::bake {
namespace {

// Three standard errors of an open-fraction estimate p from n samples (a floor of 1/n for p at 0 or 1).
double three_sigma(double p, int n) { return 3.0 * std::sqrt(std::max(p * (1 - p), 1.0 / n) / n); }

Mesh quad(float half, float z) {
  Mesh m;
  m.positions = {{-half, -half, z}, {half, -half, z}, {half, half, z}, {-half, half, z}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

// The open box: a 2 x 2 floor at z = 0 and four walls 2 high, facing inward, no top.
Mesh open_box() {
  Mesh m = test::make_cube();  // [0,1]^3, outward
  for (glm::vec3& p : m.positions) p = (p - glm::vec3(0.5f, 0.5f, 0.0f)) * glm::vec3(2.0f, 2.0f, 2.0f);
  flip_winding(m);  // inward
  m.indices.erase(m.indices.begin() + 6, m.indices.begin() + 12);  // remove the top (z = 2)
  return m;
}

TEST(AoIntegrator, ALonePlaneIsFullyOpen) {
  auto scene = raytrace::RayScene::build(quad(1.0f, 0.0f));
  ASSERT_TRUE(scene.ok());
  auto ao = ambient_occlusion(**scene, {{0, 0, 0}, {0.9f, -0.9f, 0}}, {{0, 0, 1}, {0, 0, 1}}, {.samples = 512});
  ASSERT_TRUE(ao.ok());
  EXPECT_EQ((*ao)[0], 1.0f);
  EXPECT_EQ((*ao)[1], 1.0f);
}

TEST(AoIntegrator, InsideAClosedSphereNothingIsOpen) {
  Mesh sphere = make_default_scene({.subdivisions = 3});
  auto scene = raytrace::RayScene::build(sphere);
  ASSERT_TRUE(scene.ok());
  auto ao = ambient_occlusion(**scene, {{0, 0, 0}}, {{0, 1, 0}}, {.samples = 1024});
  ASSERT_TRUE(ao.ok());
  EXPECT_EQ((*ao)[0], 0.0f);
  // Seen from inside, every face is a back face: ignoring those, everything is open.
  ao = ambient_occlusion(**scene, {{0, 0, 0}}, {{0, 1, 0}}, {.samples = 1024, .ignore_backfaces = true});
  ASSERT_TRUE(ao.ok());
  EXPECT_EQ((*ao)[0], 1.0f);
}

TEST(AoIntegrator, FloorOfAnOpenBoxSeesTheViewFactorOfTheOpening) {
  // A point at the centre of the floor of a 2 x 2 x 2 open box: the view factor to the 2 x 2
  // opening 2 above, four corner rectangles of 1 x 1 at distance 2 (A = B = 1/2):
  // F = 4 / (2 pi) [A / sqrt(1 + A^2) atan(B / sqrt(1 + A^2)) + B / sqrt(1 + B^2) atan(A / sqrt(1 + B^2))].
  const double A = 0.5, s = std::sqrt(1 + A * A);
  const double F = 4.0 / (2.0 * M_PI) * 2.0 * (A / s) * std::atan(A / s);
  auto scene = raytrace::RayScene::build(open_box());
  ASSERT_TRUE(scene.ok());
  for (int n : {256, 4096}) {
    auto ao = ambient_occlusion(**scene, {{0, 0, 0}}, {{0, 0, 1}}, {.samples = n, .seed = 3});
    ASSERT_TRUE(ao.ok());
    EXPECT_NEAR((*ao)[0], F, three_sigma(F, n)) << n << " samples";
  }
  // With a maximum distance shorter than the walls' nearest point (1 away), nothing occludes.
  auto near = ambient_occlusion(**scene, {{0, 0, 0}}, {{0, 0, 1}}, {.samples = 256, .max_distance = 0.5f / 3.4641f});
  ASSERT_TRUE(near.ok());
  EXPECT_EQ((*near)[0], 1.0f);
}

TEST(AoIntegrator, SameResultWhateverTheThreadCount) {
  Mesh m = make_default_scene();
  auto scene = raytrace::RayScene::build(m);
  ASSERT_TRUE(scene.ok());
  const std::vector<glm::vec3>& p = m.positions;
  const std::vector<glm::vec3>& n = m.normals;
  auto one = ambient_occlusion(**scene, p, n, {.samples = 64, .seed = 9, .threads = 1});
  auto two = ambient_occlusion(**scene, p, n, {.samples = 64, .seed = 9, .threads = 2});
  auto other = ambient_occlusion(**scene, p, n, {.samples = 64, .seed = 10, .threads = 2});
  ASSERT_TRUE(one.ok() && two.ok() && other.ok());
  EXPECT_EQ(*one, *two);
  EXPECT_NE(*one, *other);
  // The crevices between the fins are much darker than the fins' tips (the scene exists for this).
  float lo = 1, hi = 0;
  for (float v : *one) {
    ASSERT_TRUE(std::isfinite(v));
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  std::printf("default scene: AO from %.3f to %.3f over %zu vertices\n", lo, hi, p.size());
  EXPECT_LT(lo, 0.7f);  // measured 0.61 in the crevices at 64 samples
  EXPECT_GT(hi - lo, 0.3f);
}

TEST(AoIntegrator, SortingAPointsDirectionsLeavesTheResultUnchanged) {
  // The packets sorted by direction trace the same rays as the sequence order: the same open
  // counts, for counts that are not a multiple of 16, beyond one sorted block (4096), and adaptive.
  Mesh m = make_default_scene();
  auto scene = raytrace::RayScene::build(m);
  ASSERT_TRUE(scene.ok());
  std::vector<glm::vec3> p, n;
  for (size_t i = 0; i < m.positions.size(); i += 20) {
    p.push_back(m.positions[i]);
    n.push_back(m.normals[i]);
  }
  for (AoOptions o : {AoOptions{.samples = 300, .seed = 4}, AoOptions{.samples = 5000, .seed = 5},
                      AoOptions{.samples = 2048, .seed = 6, .adaptive_tolerance = 0.5f / 255, .adaptive_min = 64}}) {
    size_t sorted_rays = 0, ordered_rays = 0;
    o.rays_cast = &sorted_rays;
    auto sorted = ambient_occlusion(**scene, p, n, o);
    o.sort_directions = false;
    o.rays_cast = &ordered_rays;
    auto ordered = ambient_occlusion(**scene, p, n, o);
    ASSERT_TRUE(sorted.ok() && ordered.ok());
    EXPECT_EQ(*sorted, *ordered) << o.samples << " samples";
    EXPECT_EQ(sorted_rays, ordered_rays);
    float lo = 1;
    for (float v : *sorted) lo = std::min(lo, v);
    EXPECT_LT(lo, 0.8f);  // occluded points are among them, so the comparison means something
  }
}

TEST(AoIntegrator, HardCasesStayFinite) {
  // A one-triangle mesh, a sliver, a zero normal, and a point far outside.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {3, 0, 0}, {2.5f, 1e-7f, 0}};
  m.indices = {0, 1, 2, 3, 4, 5};
  auto scene = raytrace::RayScene::build(m);
  ASSERT_TRUE(scene.ok());
  auto ao = ambient_occlusion(**scene, {{0.2f, 0.2f, 0}, {2.5f, 0, 0}, {1e6f, 0, 0}}, {{0, 0, 0}, {0, 0, -1}, {1, 0, 0}},
                              {.samples = 33});
  ASSERT_TRUE(ao.ok());
  for (float v : *ao) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 1.0f);
  }
  EXPECT_FALSE(ambient_occlusion(**scene, {{0, 0, 0}}, {{0, 0, 1}}, {.samples = 0}).ok());
  EXPECT_FALSE(raytrace::RayScene::build(Mesh{}).ok());
}

}  // namespace
}  // namespace lucent::bake

// The whole bake (atlas, texels, Eq. 1, dilation) against known answers, texel by texel.
#include <glm/geometric.hpp>

#include "bake/baker.h"

namespace lucent::bake {
namespace {

TEST(Bake, ACubeIsOpenInEveryTexelIncludingTheSeams) {
  // Every point of a convex closed surface sees only sky: AO = 1 in every covered texel, also in
  // texels that a triangle covers only partly (the seams), and after dilation into the gutters.
  // Flat normals (vertices split per face): smooth corner normals would tilt the hemispheres
  // near the edges into the neighbouring faces, as any baker's would.
  const Mesh shared = test::make_cube();
  Mesh cube;
  for (size_t t = 0; t < shared.triangle_count(); ++t) {
    const glm::vec3 a = shared.positions[shared.indices[3 * t]], b = shared.positions[shared.indices[3 * t + 1]],
                    c = shared.positions[shared.indices[3 * t + 2]];
    const glm::vec3 fn = glm::normalize(glm::cross(b - a, c - a));
    for (const glm::vec3& p : {a, b, c}) {
      cube.indices.push_back(uint32_t(cube.positions.size()));
      cube.positions.push_back(p);
      cube.normals.push_back(fn);
    }
  }
  BakeOptions o;
  o.resolution = 64;
  o.samples = 64;
  Result<BakeResult> b = bake_ao(cube, o);
  ASSERT_TRUE(b.ok()) << b.error().message;
  size_t ones = 0;
  for (float v : b->ao.pixels) {
    ASSERT_TRUE(std::isfinite(v));
    ones += v == 1.0f;
  }
  EXPECT_GE(ones, b->texels);  // the covered texels and the dilated ones
  EXPECT_GT(b->texels, 0u);
  EXPECT_EQ(b->rays, b->texels * 64);
}

TEST(Bake, DenoisingLowersTheErrorAgainstAConvergedBake) {
  // The default scene's crevices at 256^2: 32 samples, with and without the denoiser, against
  // 2048 samples (every pixel, the dilated gutters included). Measured: 0.75 of the plain error at
  // sigma 0.5 and 0.57 at sigma 1; asserted below 0.82 and 0.65.
  BakeOptions o;
  o.resolution = 256;
  o.samples = 2048;
  o.denoise = 0;  // the reference and the plain bake without it
  Result<BakeResult> ref = bake_ao(make_default_scene(), o);
  ASSERT_TRUE(ref.ok()) << ref.error().message;
  o.samples = 32;
  Result<BakeResult> plain = bake_ao(make_default_scene(), o);
  ASSERT_TRUE(plain.ok());
  auto rmse = [&](const BakeResult& b) {
    double se = 0;
    for (size_t i = 0; i < b.ao.pixels.size(); ++i) se += std::pow(double(b.ao.pixels[i]) - double(ref->ao.pixels[i]), 2);
    return std::sqrt(se / double(b.ao.pixels.size()));
  };
  const double e_plain = rmse(*plain);
  for (auto [sigma, bound] : {std::pair{0.5f, 0.82}, std::pair{1.0f, 0.65}}) {
    o.denoise = sigma;
    Result<BakeResult> d = bake_ao(make_default_scene(), o);
    ASSERT_TRUE(d.ok());
    const double e = rmse(*d);
    std::printf("denoise sigma %.1f: RMSE %.5f against %.5f without\n", double(sigma), e, e_plain);
    EXPECT_LT(e, bound * e_plain);
    for (float v : d->ao.pixels) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f && v <= 1.0f);
  }
}

TEST(Bake, OneTriangleSliversAndDegenerateFacesStayFinite) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {3, 0, 0}, {2.5f, 1e-6f, 0}, {5, 0, 0}};
  m.indices = {0, 1, 2, 3, 4, 5, 6, 6, 6};  // a triangle, a sliver, a point
  for (const Mesh& mesh : {m, [] {
                             Mesh one;
                             one.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
                             one.indices = {0, 1, 2};
                             return one;
                           }()}) {
    Mesh copy = mesh;
    Result<SanitizeReport> clean = sanitize_mesh(copy, "test");
    ASSERT_TRUE(clean.ok());
    BakeOptions o;
    o.resolution = 32;
    o.samples = 16;
    Result<BakeResult> b = bake_ao(copy, o);
    ASSERT_TRUE(b.ok()) << b.error().message;
    for (float v : b->ao.pixels) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f && v <= 1.0f);
    // A lone flat surface: fully open wherever it is covered.
    size_t ones = 0;
    for (float v : b->ao.pixels) ones += v == 1.0f;
    EXPECT_GE(ones, b->texels);
  }
}

TEST(Bake, AdaptiveSamplingStopsOpenTexelsEarlyAndStaysDeterministic) {
  Mesh sphere = make_default_scene({.subdivisions = 3});
  auto scene = raytrace::RayScene::build(sphere);
  ASSERT_TRUE(scene.ok());
  std::vector<glm::vec3> p, n;
  for (size_t i = 0; i < sphere.positions.size(); i += 7) {
    p.push_back(sphere.positions[i]);
    n.push_back(glm::normalize(sphere.positions[i]));
  }
  size_t fixed_rays = 0, adaptive_rays = 0, adaptive_rays_1 = 0;
  AoOptions o{.samples = 1024, .seed = 3};
  o.rays_cast = &fixed_rays;
  auto fixed = ambient_occlusion(**scene, p, n, o);
  o.adaptive_tolerance = 0.5f / 255;
  o.adaptive_min = 128;
  o.rays_cast = &adaptive_rays;
  auto adaptive = ambient_occlusion(**scene, p, n, o);
  o.threads = 1;
  o.rays_cast = &adaptive_rays_1;
  auto adaptive_1 = ambient_occlusion(**scene, p, n, o);
  ASSERT_TRUE(fixed.ok() && adaptive.ok() && adaptive_1.ok());
  EXPECT_EQ(fixed_rays, p.size() * 1024);
  EXPECT_LT(adaptive_rays, fixed_rays);
  // The points the fixed run found open everywhere are 1 at 64 and at 128 samples: each stops at
  // exactly 128 rays.
  std::vector<glm::vec3> op, on;
  for (size_t i = 0; i < p.size(); ++i)
    if ((*fixed)[i] == 1.0f) {
      op.push_back(p[i]);
      on.push_back(n[i]);
    }
  ASSERT_GE(op.size(), 3u);
  size_t open_rays = 0;
  o.rays_cast = &open_rays;
  auto open = ambient_occlusion(**scene, op, on, o);
  ASSERT_TRUE(open.ok());
  EXPECT_EQ(open_rays, op.size() * 128);
  for (float v : *open) EXPECT_EQ(v, 1.0f);
  EXPECT_EQ(*adaptive, *adaptive_1);         // the same for any thread count
  EXPECT_EQ(adaptive_rays, adaptive_rays_1);
  double se = 0;
  for (size_t i = 0; i < p.size(); ++i) se += std::pow(double((*adaptive)[i]) - double((*fixed)[i]), 2);
  EXPECT_LT(std::sqrt(se / double(p.size())), 2.0 / 255);
}

}  // namespace
}  // namespace lucent::bake
