// The UV atlas and texel rasterisation: no overlaps, no flips, the gutter, partly covered texels.
#include <gtest/gtest.h>

#include <cmath>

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
  Mesh cube = test::make_cube();
  ASSERT_TRUE(make_atlas(cube, {.resolution = 128, .gutter = 4}).ok());
  // Rasterise each face pair's texels (partly covered ones too); texels of different charts are
  // at least the gutter apart: grow each chart by gutter / 2 - 1 and no texel is claimed twice.
  const TexelSet all = rasterize_texels(cube, 128);
  std::vector<int> chart(128 * 128, -1);
  for (size_t f = 0; f < 6; ++f) {
    Mesh face;
    for (int k = 0; k < 6; ++k) {
      const uint32_t v = cube.indices[6 * f + size_t(k)];
      face.positions.push_back(cube.positions[v]);
      face.normals.push_back(cube.normals[v]);
      face.uvs.push_back(cube.uvs[v]);
      face.indices.push_back(uint32_t(k));
    }
    for (uint32_t t : rasterize_texels(face, 128).texel) {
      const int x = int(t % 128), y = int(t / 128);
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= 128 || yy >= 128) continue;
          int& c = chart[size_t(yy * 128 + xx)];
          EXPECT_TRUE(c < 0 || c == int(f)) << "charts " << c << " and " << f << " meet at " << xx << "," << yy;
          c = int(f);
        }
    }
  }
  EXPECT_GT(all.texel.size(), all.fully_covered);  // partly covered texels were added
}

TEST(Atlas, DefaultSceneHasValidUvs) {
  Mesh m = make_default_scene({.subdivisions = 5});
  Result<AtlasReport> r = make_atlas(m, {.resolution = 1024});
  ASSERT_TRUE(r.ok()) << r.error().message;
  std::printf("default scene: %d charts, utilisation %.1f %%, stretch mean %.2f max %.2f\n", r->charts,
              100 * r->utilization, r->mean_stretch, r->max_stretch);
  Status ok = check_uvs(m, 1024);  // the star-shaped scene cannot fold
  EXPECT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_GE(r->mean_stretch, 1.0);
}

TEST(Atlas, CheckFindsOverlapsAndFlips) {
  Mesh q;
  q.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  q.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  q.indices = {0, 1, 2, 0, 2, 3, 0, 1, 2};  // the first triangle twice
  Status s = check_uvs(q, 64);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("overlapping"), std::string::npos) << s.error().message;
  q.indices = {0, 1, 2, 0, 3, 2};  // the second one wound the other way in UV
  s = check_uvs(q, 64);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("flipped"), std::string::npos) << s.error().message;
  q.uvs[2] = {1.5f, 1};
  EXPECT_FALSE(check_uvs(q, 64).ok());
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

}  // namespace
}  // namespace lucent::bake
