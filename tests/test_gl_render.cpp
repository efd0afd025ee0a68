// Offscreen OpenGL through EGL (llvmpipe here): a known scene against the CPU formula.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/default_scene.h"
#include "render/gl_context.h"
#include "render/lambert_renderer.h"
#include "render/stimulus_file.h"
#include "render/stimulus_renderer.h"
#include "test_support.h"

namespace lucent {
namespace {

// 8-bit quantisation is 1/255; llvmpipe's pow and our std::pow differ in the last bits, so allow
// one and a half levels.
constexpr float kTol = 1.5f / 255.0f;

Mesh unit_quad(bool with_normals) {
  Mesh m;
  m.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  m.indices = {0, 1, 2, 0, 2, 3};
  if (with_normals) m.normals.assign(4, glm::vec3(0, 0, 1));
  return m;
}

Camera ortho_front() {
  Camera c;
  c.orthographic = true;
  c.ortho_half_height = 2.0f;  // the quad covers the middle half of the image
  c.eye = {0, 0, 5};
  c.near_plane = 0.1f;
  c.far_plane = 10.0f;
  return c;
}

// The app marks pre-flight places with Camera::to_pixels: known answers for a perspective camera.
TEST(Camera, ToPixelsPutsTheTargetInTheMiddleAndTheFrustumEdgeOnTheBorder) {
  Camera c;
  c.eye = {0, 0, 10};
  c.target = {0, 0, 0};
  c.vertical_fov_deg = 40.0f;
  c.near_plane = 0.1f;
  c.far_plane = 100.0f;
  const int w = 800, h = 600;
  std::optional<glm::vec2> mid = c.to_pixels({0, 0, 0}, w, h);
  ASSERT_TRUE(mid.has_value());
  EXPECT_NEAR(mid->x, 400.0f, 1e-3f);
  EXPECT_NEAR(mid->y, 300.0f, 1e-3f);
  // A point on the top edge of the field of view at the target's depth: the first row (y = 0).
  const float top = 10.0f * std::tan(20.0f * 3.14159265f / 180.0f);
  std::optional<glm::vec2> edge = c.to_pixels({0, top, 0}, w, h);
  ASSERT_TRUE(edge.has_value());
  EXPECT_NEAR(edge->x, 400.0f, 1e-3f);
  EXPECT_NEAR(edge->y, 0.0f, 1e-2f);
  // Right of the target by the same amount, scaled by the aspect: x = 400 + 300.
  std::optional<glm::vec2> right = c.to_pixels({top, 0, 0}, w, h);
  ASSERT_TRUE(right.has_value());
  EXPECT_NEAR(right->x, 700.0f, 1e-2f);
  EXPECT_FALSE(c.to_pixels({0, 0, 20}, w, h).has_value());  // behind the eye
  EXPECT_FALSE(c.to_pixels({0, 0, 0}, 0, h).has_value());
}

class GlRender : public ::testing::Test {
 protected:
  void SetUp() override {
    auto ctx = create_offscreen_context();
    ASSERT_TRUE(ctx.ok()) << ctx.error().message;
    ctx_ = std::move(ctx).value();
  }
  std::unique_ptr<GlContext> ctx_;
};

TEST_F(GlRender, ContextIsCoreProfile33OrNewer) {
  const GlContextInfo info = ctx_->info();
  EXPECT_TRUE(info.major > 3 || (info.major == 3 && info.minor >= 3)) << info.version;
  EXPECT_FALSE(info.renderer.empty());
}

TEST_F(GlRender, LitQuadMatchesTheCpuFormula) {
  LambertParams p;
  p.albedo = {0.6f, 0.4f, 0.2f};
  p.light_dir = {0.0f, std::sin(1.0471976f), std::cos(1.0471976f)};  // 60 degrees from +z: cos = 0.5
  p.light_intensity = 1.0f;
  p.ambient = 0.1f;
  p.background = {0.25f, 0.5f, 0.75f};
  for (bool normals : {true, false}) {
    Result<Image> img = render_lambert(unit_quad(normals), ortho_front(), p, {64, 48});
    ASSERT_TRUE(img.ok()) << img.error().message;
    ASSERT_EQ(img->width, 64);
    ASSERT_EQ(img->height, 48);
    const glm::vec3 lin = lambert_shade({0, 0, 1}, p);
    EXPECT_NEAR(lin.r, 0.6f * 0.6f, 1e-6f);  // albedo * (ambient + 0.5)
    for (auto [x, y] : {std::pair{32, 24}, {20, 15}, {43, 32}}) {
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(img->at(x, y, c), srgb_encode(lin[c]), kTol) << "normals " << normals << " pixel " << x << "," << y;
    }
    // Outside the quad: the background, exactly as cleared.
    for (auto [x, y] : {std::pair{0, 0}, {63, 47}, {5, 24}}) {
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(img->at(x, y, c), p.background[c], 0.51f / 255.0f);  // one rounding
    }
  }
}

TEST_F(GlRender, QuadCoversTheExpectedPixels) {
  // Ortho half-height 2 over 48 rows: the quad's [-1, 1] spans rows 12..35 and, at aspect 4:3,
  // columns 16..47 (half-width 2.667 over 64 columns: 12 px per unit).
  LambertParams p;
  p.background = {0, 0, 0};
  Result<Image> img = render_lambert(unit_quad(true), ortho_front(), p, {64, 48});
  ASSERT_TRUE(img.ok());
  int covered = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) covered += img->at(x, y, 1) > 0.0f ? 1 : 0;
  EXPECT_EQ(covered, 24 * 24);
}

TEST_F(GlRender, DefaultSceneIsFramedAndFinite) {
  const Mesh scene = make_default_scene();
  const RenderSize size{160, 120};
  const Camera cam = frame_bounds(compute_bounds(scene), 160.0f / 120.0f);
  LambertParams p;
  Result<Image> img = render_lambert(scene, cam, p, size);
  ASSERT_TRUE(img.ok()) << img.error().message;
  int object = 0;
  bool border_is_background = true;
  for (float v : img->pixels) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f && v <= 1.0f) << v;  // a display image
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      const bool bg = std::abs(img->at(x, y, 0) - p.background.r) < 0.5f / 255.0f &&
                      std::abs(img->at(x, y, 2) - p.background.b) < 0.5f / 255.0f;
      object += bg ? 0 : 1;
      if (x == 0 || y == 0 || x == size.width - 1 || y == size.height - 1) border_is_background &= bg;
    }
  EXPECT_TRUE(border_is_background) << "the object touches the frame";
  EXPECT_GT(object, size.width * size.height / 10);  // and fills a good part of it
  // The centre sees the object, lit above the ambient floor.
  EXPECT_GT(img->at(80, 60, 0), srgb_encode(p.albedo.r * p.ambient));
  // The stimulus renderer's linear float output of the same scene, in every mode under every
  // booth: each channel finite and within [0, kMaxRadiance], the background where it was put.
  StimulusSpec spec;
  Result<LoadedStimulus> stim = load_stimulus_files(spec);
  ASSERT_TRUE(stim.ok()) << stim.error().message;
  StimulusRenderer renderer;
  for (ward::Mode mode : {ward::Mode::Opaque, ward::Mode::Reversed, ward::Mode::Translucent})
    for (LightingPreset preset : {LightingPreset::Diffused, LightingPreset::Top, LightingPreset::Front,
                                  LightingPreset::Back, LightingPreset::Directional}) {
      stim->spec.material.mode = mode;
      stim->spec.lighting = preset;
      Result<RenderOutput> out = renderer.render(stim->scene(), size);
      ASSERT_TRUE(out.ok()) << out.error().message;
      int covered = 0;
      for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
          for (int c = 0; c < 4; ++c) {
            const float v = out->color.at(x, y, c);
            ASSERT_TRUE(std::isfinite(v) && v >= 0.0f && v <= ward::kMaxRadiance)
                << ward::mode_name(mode) << " " << preset_name(preset) << " pixel " << x << "," << y << ": " << v;
          }
          covered += out->color.at(x, y, 3) > 0.0f;
        }
      EXPECT_GT(covered, size.width * size.height / 10) << "the object is in the frame";
    }
}

TEST_F(GlRender, ASphereFramedWithMargin11SpansItsShareOfTheHeight) {
  // A sphere of radius r seen from distance d = margin r / sin(fov / 2) has an outline of angular
  // radius asin(sin(fov / 2) / margin): tan(13.61 deg) / tan(15 deg) = 0.904 of the height for a
  // 30-degree field of view and margin 1.1, whatever r and the centre.
  const Mesh sphere = test::icosphere(2.5f, 4);
  Mesh moved = sphere;
  for (glm::vec3& p : moved.positions) p += glm::vec3(3, -1, 7);
  const RenderSize size{200, 150};
  const Camera cam = frame_sphere({3, -1, 7}, bounding_radius(moved, {3, -1, 7}), 200.0f / 150.0f);
  EXPECT_NEAR(bounding_radius(moved, {3, -1, 7}), 2.5f, 1e-4f);
  LambertParams p;
  Result<Image> img = render_lambert(moved, cam, p, size);
  ASSERT_TRUE(img.ok()) << img.error().message;
  int top = size.height, bottom = -1;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      if (std::abs(img->at(x, y, 0) - p.background.r) > 0.5f / 255.0f) {
        top = std::min(top, y);
        bottom = std::max(bottom, y);
      }
  const double expect = std::tan(std::asin(std::sin(15.0 * 3.14159265358979 / 180.0) / 1.1)) / std::tan(15.0 * 3.14159265358979 / 180.0);
  EXPECT_NEAR(double(bottom - top + 1) / size.height, expect, 2.0 / size.height);
}

TEST_F(GlRender, StimuliFillTheFrame) {
  // The default stimulus: the default scene's own bounding sphere (not its box's) fits the view,
  // so the object spans well over half the width of a 4:3 frame and touches no border.
  Result<LoadedStimulus> stim = load_stimulus_files(StimulusSpec{});
  ASSERT_TRUE(stim.ok());
  const StimulusScene sc = stim->scene();
  const RenderSize size{160, 120};
  LambertParams p;
  Result<Image> img = render_lambert(*sc.mesh, sc.camera, p, size);
  ASSERT_TRUE(img.ok());
  int left = size.width, right = -1, top = size.height, bottom = -1;
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      if (std::abs(img->at(x, y, 0) - p.background.r) > 0.5f / 255.0f) {
        left = std::min(left, x), right = std::max(right, x), top = std::min(top, y), bottom = std::max(bottom, y);
      }
  EXPECT_GT(double(right - left + 1) / size.width, 0.55);
  EXPECT_GT(left, 0);
  EXPECT_LT(right, size.width - 1);
  EXPECT_GT(top, 0);
  EXPECT_LT(bottom, size.height - 1);
}

TEST_F(GlRender, RefusesImpossibleSizes) {
  Result<Image> img = render_lambert(unit_quad(true), ortho_front(), {}, {0, 10});
  ASSERT_FALSE(img.ok());
  EXPECT_NE(img.error().message.find("out of range"), std::string::npos);
}

TEST(LambertCpu, HardCasesStayFinite) {
  LambertParams p;
  EXPECT_EQ(lambert_shade({0, 0, 0}, p), p.albedo * p.ambient);  // zero normal: ambient only
  p.light_dir = {0, 0, 0};
  const glm::vec3 v = lambert_shade({0, 0, 1}, p);
  EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z));
  EXPECT_EQ(srgb_encode(std::nanf("")), 0.0f);
  EXPECT_NEAR(srgb_encode(2.0f), 1.0f, 1e-6f);
  EXPECT_NEAR(srgb_encode(0.5f), 0.7353569f, 1e-6f);  // the sRGB curve's known value
}

}  // namespace
}  // namespace lucent
