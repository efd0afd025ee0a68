// The stimulus shader under the shared data's Lebombo map (the map the paper used): GPU against
// the C++ twin. Label full: needs ../shared/data.
#include <gtest/gtest.h>

#include <cmath>

#include "core/default_scene.h"
#include "io/image_io.h"
#include "render/gl_context.h"
#include "render/stimulus_renderer.h"
#include "test_support.h"

namespace lucent {
namespace {

TEST(SharedRender, GpuMatchesTwinUnderTheLebomboMap) {
  LUCENT_NEED_DATA(data);
  Result<Environment> env = load_environment(data / "env/lebombo_1k.hdr");
  ASSERT_TRUE(env.ok()) << env.error().message;
  // The data README: mean luminance 0.65 over the pixels (the solid-angle mean that normalises the
  // map weighs the bright window rows near the horizon more: 0.72).
  Result<Image> img = read_image(data / "env/lebombo_1k.hdr");
  ASSERT_TRUE(img.ok());
  double lum = 0;
  for (int y = 0; y < img->height; ++y)
    for (int x = 0; x < img->width; ++x)
      lum += 0.2126 * img->at(x, y, 0) + 0.7152 * img->at(x, y, 1) + 0.0722 * img->at(x, y, 2);
  EXPECT_NEAR(lum / (double(img->width) * img->height), 0.65, 0.01);
  EXPECT_NEAR(1.0f / env->scale, 0.72f, 0.02f);

  auto ctx = create_offscreen_context();
  ASSERT_TRUE(ctx.ok()) << ctx.error().message;
  StimulusRenderer renderer;
  const Mesh mesh = make_default_scene({.subdivisions = 4});
  for (ward::Mode mode : {ward::Mode::Opaque, ward::Mode::Reversed}) {
    StimulusScene s;
    s.mesh = &mesh;
    s.material.mode = mode;
    s.material.rho_s = 0.2f;
    s.lighting.preset = LightingPreset::Diffused;
    s.lighting.environment = std::make_shared<Environment>(*env);
    s.camera = frame_bounds(compute_bounds(mesh), 4.0f / 3.0f);
    Result<RenderOutput> out = renderer.render(s, {96, 72}, true);
    ASSERT_TRUE(out.ok()) << out.error().message;
    const Image twin = shade_gbuffer(*out, s);
    int bad = 0, object = 0;
    for (size_t i = 0; i < twin.pixels.size(); ++i) {
      if (i % 4 == 3) {
        object += out->color.pixels[i] > 0 ? 1 : 0;
        continue;
      }
      const float g = out->color.pixels[i], t = twin.pixels[i];
      bad += std::abs(g - t) <= 2e-3f + 2e-3f * std::abs(t) ? 0 : 1;  // as in test_stimulus_shader
    }
    EXPECT_EQ(bad, 0);
    EXPECT_GT(object, 96 * 72 / 10);
  }
}

}  // namespace
}  // namespace lucent
