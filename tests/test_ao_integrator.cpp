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
  auto scene = RayScene::build(quad(1.0f, 0.0f));
  ASSERT_TRUE(scene.ok());
  auto ao = ambient_occlusion(**scene, {{0, 0, 0}, {0.9f, -0.9f, 0}}, {{0, 0, 1}, {0, 0, 1}}, {.samples = 512});
  ASSERT_TRUE(ao.ok());
  EXPECT_EQ((*ao)[0], 1.0f);
  EXPECT_EQ((*ao)[1], 1.0f);
}

TEST(AoIntegrator, InsideAClosedSphereNothingIsOpen) {
  Mesh sphere = make_default_scene({.subdivisions = 3});
  auto scene = RayScene::build(sphere);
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
  auto scene = RayScene::build(open_box());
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
  auto scene = RayScene::build(m);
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

TEST(AoIntegrator, HardCasesStayFinite) {
  // A one-triangle mesh, a sliver, a zero normal, and a point far outside.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {3, 0, 0}, {2.5f, 1e-7f, 0}};
  m.indices = {0, 1, 2, 3, 4, 5};
  auto scene = RayScene::build(m);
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
  EXPECT_FALSE(RayScene::build(Mesh{}).ok());
}

}  // namespace
}  // namespace lucent::bake
