// The UV atlas and texel rasterisation: no overlaps, no flips, the gutter, partly covered texels.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/geometric.hpp>

#include "bake/atlas.h"
#include "bake/texels.h"
#include "core/default_scene.h"
#include "test_support.h"

namespace lucent::bake {
namespace {

TEST(Atlas, CubeGetsSixChartsWithoutOverlapOrFlip) {
  Mesh cube = test::make_cube();
  Result<AtlasReport> r = make_atlas(cube, {.resolution = 256, .gutter = 4});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->kept_own_uvs);
  EXPECT_EQ(r->charts, 6);
  EXPECT_EQ(cube.triangle_count(), 12u);
  EXPECT_EQ(cube.vertex_count(), 24u);  // split at the chart borders
  EXPECT_NEAR(r->max_stretch, 1.0, 1e-6);  // planar faces project without stretch
  Status ok = check_uvs(cube, 256);
  EXPECT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_GT(r->utilization, 0.3);
  // A second pass keeps the UVs it made.
  Result<AtlasReport> again = make_atlas(cube, {.resolution = 256});
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->kept_own_uvs);
}

TEST(Atlas, ChartsKeepTheirGutter) {
  // Every texel a chart's triangles touch (partly covered ones too) lies more than the gutter
  // from every texel of another chart: 4 empty texels between them, in all eight directions.
  constexpr int kRes = 128, kGutter = 4;
  Mesh cube = test::make_cube();
  ASSERT_TRUE(make_atlas(cube, {.resolution = kRes, .gutter = kGutter}).ok());
  std::vector<std::vector<uint32_t>> texels(6);
  for (size_t f = 0; f < 6; ++f) {  // the six faces are the six charts (two triangles each)
    Mesh face;
    for (int k = 0; k < 6; ++k) {
      const uint32_t v = cube.indices[6 * f + size_t(k)];
      face.positions.push_back(cube.positions[v]);
      face.normals.push_back(cube.normals[v]);
      face.uvs.push_back(cube.uvs[v]);
      face.indices.push_back(uint32_t(k));
    }
    texels[f] = rasterize_texels(face, kRes).texel;
    ASSERT_FALSE(texels[f].empty());
  }
  int nearest = kRes;  // the smallest Chebyshev distance between texels of two charts
  for (size_t a = 0; a < 6; ++a)
    for (size_t b = a + 1; b < 6; ++b)
      for (uint32_t ta : texels[a])
        for (uint32_t tb : texels[b]) {
          const int d = std::max(std::abs(int(ta % kRes) - int(tb % kRes)), std::abs(int(ta / kRes) - int(tb / kRes)));
          nearest = std::min(nearest, d);
        }
  EXPECT_GE(nearest, kGutter + 1);
  EXPECT_LE(nearest, 4 * kGutter);  // and the packer does not waste the square on wide gaps
  const TexelSet all = rasterize_texels(cube, kRes);
  EXPECT_GT(all.texel.size(), all.fully_covered);  // partly covered texels were added
}

TEST(Atlas, DefaultSceneHasValidUvs) {
  Mesh m = make_default_scene({.subdivisions = 5});
  const Mesh before = m;
  constexpr int kRes = 1024;
  Result<AtlasReport> r = make_atlas(m, {.resolution = kRes, .max_angle_deg = 50});
  ASSERT_TRUE(r.ok()) << r.error().message;
  std::printf("default scene: %d charts, utilisation %.1f %%, stretch mean %.2f max %.2f\n", r->charts,
              100 * r->utilization, r->mean_stretch, r->max_stretch);
  Status ok = check_uvs(m, kRes);  // the star-shaped scene cannot fold
  EXPECT_TRUE(ok.ok()) << ok.error().message;
  // The stretch from the UVs themselves: a triangle's flattened area is its UV area over the
  // packing scale squared. Each chart's faces lie within 50 degrees of its seed's normal and are
  // projected onto their area-weighted mean normal a, so sum(flattened) = |sum(A_i n_i)| >=
  // sum(A_i n_i . seed) >= cos 50 sum(A_i): the total 3D area over the total flattened area is at
  // most 1 / cos 50 = 1.556. And the reported mean is the area-weighted mean of A_i / flat_i.
  ASSERT_GT(r->texels_per_unit, 0.0);
  ASSERT_EQ(m.triangle_count(), before.triangle_count());
  const double s2 = r->texels_per_unit * r->texels_per_unit;
  double area3 = 0, flat = 0, weighted = 0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const uint32_t* i = &m.indices[3 * t];
    const double a3 = 0.5 * glm::length(glm::cross(glm::dvec3(m.positions[i[1]] - m.positions[i[0]]),
                                                   glm::dvec3(m.positions[i[2]] - m.positions[i[0]])));
    const glm::dvec2 e1 = glm::dvec2(m.uvs[i[1]] - m.uvs[i[0]]) * double(kRes),
                     e2 = glm::dvec2(m.uvs[i[2]] - m.uvs[i[0]]) * double(kRes);
    const double f = 0.5 * std::abs(e1.x * e2.y - e1.y * e2.x) / s2;
    area3 += a3;
    flat += f;
    if (f > 0) weighted += a3 * a3 / f;
  }
  EXPECT_LE(area3 / flat, 1.0 / std::cos(50.0 * M_PI / 180.0));
  EXPECT_GE(area3 / flat, 1.0);  // a projection never enlarges
  EXPECT_NEAR(weighted / area3, r->mean_stretch, 0.01 * r->mean_stretch);  // UVs are floats
  // A narrower cone flattens less.
  Mesh narrow = before;
  Result<AtlasReport> rn = make_atlas(narrow, {.resolution = kRes, .max_angle_deg = 20});
  ASSERT_TRUE(rn.ok());
  EXPECT_LT(rn->mean_stretch, r->mean_stretch);
  EXPECT_LE(rn->mean_stretch, 1.0 / std::cos(2 * 20.0 * M_PI / 180.0));
}

TEST(Atlas, CheckFindsOverlapsAndFlips) {
  Mesh q;
  q.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  q.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  q.indices = {0, 1, 2, 0, 2, 3};
  ASSERT_TRUE(check_uvs(q, 64).ok());  // the valid quad the three cases break one way each
  q.indices = {0, 1, 2, 0, 2, 3, 0, 1, 2};  // the first triangle twice
  Status s = check_uvs(q, 64);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("overlapping"), std::string::npos) << s.error().message;
  q.indices = {0, 1, 2, 0, 3, 2};  // the second one wound the other way in UV
  s = check_uvs(q, 64);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("flipped"), std::string::npos) << s.error().message;
  q.indices = {0, 1, 2, 0, 2, 3};  // wound alike again, with one UV outside the square
  q.uvs[2] = {1.5f, 1};
  s = check_uvs(q, 64);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("vertex 2 lies outside [0, 1]"), std::string::npos) << s.error().message;
}

TEST(Texels, AFullQuadCoversEveryTexelWithInterpolatedPoints) {
  Mesh q;
  q.positions = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
  q.normals.assign(4, glm::vec3(0, 0, 1));
  q.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  q.indices = {0, 1, 2, 0, 2, 3};
  const TexelSet ts = rasterize_texels(q, 16);
  EXPECT_EQ(ts.texel.size(), 256u);
  EXPECT_EQ(ts.fully_covered, 256u);
  for (size_t i = 0; i < ts.texel.size(); ++i) {
    const int x = int(ts.texel[i] % 16), y = int(ts.texel[i] / 16);
    // Row 0 is the image's top: v = 1, so y in the world is 2.
    EXPECT_NEAR(ts.position[i].x, (x + 0.5f) / 8.0f, 1e-5f);
    EXPECT_NEAR(ts.position[i].y, 2.0f - (y + 0.5f) / 8.0f, 1e-5f);
  }
}

TEST(Texels, DilationFillsTheGutterFromItsNeighbours) {
  Image img(8, 1, 1, 0.0f);
  std::vector<uint8_t> covered(8, 0);
  img.at(3, 0, 0) = 0.5f;
  covered[3] = 1;
  dilate(img, covered, 2);
  EXPECT_FLOAT_EQ(img.at(1, 0, 0), 0.5f);
  EXPECT_FLOAT_EQ(img.at(5, 0, 0), 0.5f);
  EXPECT_EQ(covered[0], 0);  // beyond two passes
  EXPECT_EQ(covered[6], 0);
}

// A flat chart of w x w texels (texel spacing h) at the top left of a res x res texture, z = 0,
// normals along +z; values by the caller.
TexelSet flat_chart(int res, int w, float h) {
  TexelSet ts;
  ts.resolution = res;
  for (int y = 0; y < w; ++y)
    for (int x = 0; x < w; ++x) {
      ts.texel.push_back(uint32_t(y * res + x));
      ts.position.push_back({x * h, y * h, 0.0f});
      ts.normal.push_back({0, 0, 1});
    }
  return ts;
}

TEST(Texels, DenoiseKeepsConstantsAndRampsAndCutsNoiseByTheKernelsFactor) {
  const int res = 256, w = 200;
  const float sigma = 0.5f;
  const TexelSet ts = flat_chart(res, w, 0.01f);
  const std::vector<float> constant(ts.texel.size(), 0.7f);
  for (float v : denoise(ts, constant, sigma, 256)) ASSERT_NEAR(v, 0.7f, 1e-6f);
  // A linear ramp is kept wherever the window is whole (the weights are symmetric).
  std::vector<float> ramp(ts.texel.size());
  for (size_t i = 0; i < ramp.size(); ++i) ramp[i] = 0.2f + 0.003f * float(ts.texel[i] % res) + 0.001f * float(ts.texel[i] / res);
  const std::vector<float> ramp_out = denoise(ts, ramp, sigma, 256);
  for (size_t i = 0; i < ramp.size(); ++i) {
    const int x = int(ts.texel[i] % res), y = int(ts.texel[i] / res);
    if (x >= 1 && y >= 1 && x < w - 1 && y < w - 1) {
      ASSERT_NEAR(ramp_out[i], ramp[i], 1e-5f) << x << "," << y;
    }
  }
  // Independent noise: the variance falls by sum(w^2) / sum(w)^2 of the 3 x 3 Gaussian weights.
  double s1 = 0, s2 = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const double wt = std::exp(-0.5 * (dx * dx + dy * dy) / (sigma * sigma));
      s1 += wt;
      s2 += wt * wt;
    }
  const double expected = s2 / (s1 * s1);  // 0.60 for sigma 0.5
  std::vector<float> noise(ts.texel.size());
  uint64_t state = 12345;
  for (float& v : noise) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    v = float(state >> 40) * 0x1p-24f;  // uniform [0, 1)
  }
  const std::vector<float> smooth = denoise(ts, noise, sigma, 0);  // no value test: all neighbours
  double var_in = 0, var_out = 0;
  size_t n = 0;
  for (size_t i = 0; i < noise.size(); ++i) {
    const int x = int(ts.texel[i] % res), y = int(ts.texel[i] / res);
    if (x < 1 || y < 1 || x >= w - 1 || y >= w - 1) continue;
    var_in += std::pow(noise[i] - 0.5, 2);
    var_out += std::pow(smooth[i] - 0.5, 2);
    ++n;
  }
  EXPECT_NEAR(var_out / var_in, expected, 0.03 * expected);  // 39 k texels: the ratio to about 1 %
  // sigma 0 leaves the values alone.
  EXPECT_EQ(denoise(ts, noise, 0.0f, 256), noise);
}

TEST(Texels, DenoiseNeverMixesAcrossChartsOrCreases) {
  const int res = 64, w = 32;
  const float h = 0.01f;
  // Columns 0-15 and 16-31 touch in the texture. Far apart on the surface (another chart), or
  // folded by 90 degrees (a crease): the left half keeps its value, the right half its own.
  for (int mode = 0; mode < 2; ++mode) {
    TexelSet ts = flat_chart(res, w, h);
    std::vector<float> v(ts.texel.size());
    for (size_t i = 0; i < ts.texel.size(); ++i) {
      const bool right = ts.texel[i] % res >= 16;
      v[i] = right ? 0.9f : 0.2f;
      if (!right) continue;
      if (mode == 0) {
        ts.position[i] += glm::vec3(0, 0, 5.0f);
      } else {
        const float x = ts.position[i].x - 15.5f * h;  // the right half turned up about x = 15.5 h
        ts.position[i] = {15.5f * h, ts.position[i].y, x};
        ts.normal[i] = {-1, 0, 0};
      }
    }
    const std::vector<float> out = denoise(ts, v, 1.0f, 0);
    for (size_t i = 0; i < out.size(); ++i) ASSERT_EQ(out[i], v[i]) << "mode " << mode << " texel " << ts.texel[i];
  }
  // All texels at one point (no spacing to measure): unchanged, and finite.
  TexelSet degenerate = flat_chart(res, 4, 0.0f);
  const std::vector<float> v(degenerate.texel.size(), 0.25f);
  EXPECT_EQ(denoise(degenerate, v, 1.0f, 256), v);
}

TEST(Texels, DenoiseKeepsAnEdgeInTheValuesThatTheNoiseCannotExplain) {
  // One flat chart, AO 0.2 left of column 16 and 0.6 from it on: a step of 0.4 where the expected
  // error of each estimate at 256 samples is 1.4 sqrt(A (1 - A)) 256^-0.75, about 0.009, so the
  // value test (three times the pair's error, about 0.04) keeps the halves apart; a step of
  // 0.01 is within it and is smoothed like the rest. Without the value test the step is blurred.
  const int res = 64, w = 32;
  const TexelSet ts = flat_chart(res, w, 0.01f);
  for (float step : {0.4f, 0.01f}) {
    std::vector<float> v(ts.texel.size());
    for (size_t i = 0; i < v.size(); ++i) v[i] = ts.texel[i] % res >= 16 ? 0.2f + step : 0.2f;
    const std::vector<float> kept = denoise(ts, v, 0.7f, 256), blurred = denoise(ts, v, 0.7f, 0);
    for (size_t i = 0; i < v.size(); ++i) {
      const int x = int(ts.texel[i] % res);
      if (step > 0.1f) {
        ASSERT_EQ(kept[i], v[i]) << "texel " << ts.texel[i];
      } else if (x == 15) {
        EXPECT_GT(kept[i], 0.2f + 1e-3f);  // smoothed across the small step
      }
      if (x == 15) {
        EXPECT_GT(blurred[i], 0.2f + 0.1f * step);
      }
    }
  }
}

}  // namespace
}  // namespace lucent::bake
