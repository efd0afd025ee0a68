// Texture selection on a Stanford scan under the paper's environment map (Lebombo). Label
// full: needs ../shared/data.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "bake/baker.h"
#include "io/image_io.h"
#include "io/mesh_import.h"
#include "test_support.h"
#include "textures/selection.h"

namespace lucent::textures {
namespace {

TEST(TexturesShared, LebomboReadsAsTheDataReadmeDescribes) {
  LUCENT_NEED_DATA(data);
  Result<Image> env = read_image(data / "env" / "lebombo_1k.hdr");
  ASSERT_TRUE(env.ok()) << env.error().message;
  EXPECT_EQ(env->width, 1024);
  EXPECT_EQ(env->height, 512);
  double sum = 0, peak = 0;
  for (int y = 0; y < env->height; ++y)
    for (int x = 0; x < env->width; ++x) {
      const double l = 0.2126 * env->at(x, y, 0) + 0.7152 * env->at(x, y, 1) + 0.0722 * env->at(x, y, 2);
      sum += l;
      peak = std::max(peak, l);
    }
  EXPECT_NEAR(sum / (1024.0 * 512.0), 0.65, 0.02);  // README: mean luminance 0.65, peak 23.3
  EXPECT_NEAR(peak, 23.3, 0.5);
  EXPECT_TRUE(EnvironmentSampler::make(*env, "lebombo").ok());
}

TEST(TexturesShared, BunnyUnderLebomboIsFiniteAndTheSameForAnyThreadCount) {
  LUCENT_NEED_DATA(data);
  Result<ImportedMesh> m = import_mesh(data / "meshes" / "bunny" / "stanford-bunny.obj", {.flip_inward = true});
  ASSERT_TRUE(m.ok()) << m.error().message;
  bake::BakeOptions bo;
  bo.resolution = 256;
  bo.samples = 32;
  Result<bake::BakeResult> b = bake::bake_ao(std::move(m->mesh), bo);
  ASSERT_TRUE(b.ok());
  Result<Image> env_img = read_image(data / "env" / "lebombo_1k.hdr");
  ASSERT_TRUE(env_img.ok());
  Result<EnvironmentSampler> env = EnvironmentSampler::make(*env_img, "lebombo");
  ASSERT_TRUE(env.ok());
  auto scene = raytrace::RayScene::build(b->mesh);
  ASSERT_TRUE(scene.ok());
  SelectionOptions o;
  o.render.width = o.render.height = 384;  // the paper's bank (centres to 180 cycles) needs 360 pixels
  o.render.spp = 16;
  o.keep_renders = false;
  std::vector<SelectionResult> runs;
  for (int threads : {1, 2}) {
    o.render.threads = threads;
    Result<SelectionResult> r = select_textures(**scene, b->mesh, b->ao, "bunny ao", *env, o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    runs.push_back(std::move(r).value());
  }
  const SelectionResult& r = runs[0];
  std::printf("bunny under Lebombo: texture 1 t %g g %g (C %.4f), texture 2 t %g g %g (SPI %.4f); %zu object pixels\n",
              r.candidates[r.texture1].params.threshold, r.candidates[r.texture1].params.gamma, r.candidates[r.texture1].score,
              r.candidates[r.texture2].params.threshold, r.candidates[r.texture2].params.gamma,
              r.candidates[r.texture2].pattern_index, r.object_pixels);
  EXPECT_GT(r.object_pixels, 20000u);  // the bunny fills a good part of the frame
  for (size_t i = 0; i < r.candidates.size(); ++i) {
    ASSERT_TRUE(std::isfinite(r.candidates[i].score));
    EXPECT_EQ(r.candidates[i].score, runs[1].candidates[i].score) << i;
    EXPECT_EQ(r.candidates[i].pattern_index, runs[1].candidates[i].pattern_index) << i;
  }
  EXPECT_EQ(r.texture1, runs[1].texture1);
  EXPECT_EQ(r.texture2, runs[1].texture2);
  // The texture that brightens the occlusions most weakly against the one that does it most:
  // Eq. 2 with threshold 192 narrows the range, so its image contrast is below threshold 1's.
  EXPECT_LT(r.candidates[27].contrast.michelson[0], r.candidates[0].contrast.michelson[0]);
}

}  // namespace
}  // namespace lucent::textures
