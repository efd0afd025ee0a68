// Stimulus files: every key read, defaults, and each refusal naming the file, line and key.
#include <gtest/gtest.h>

#include "render/stimulus_file.h"
#include "test_support.h"

namespace lucent {
namespace {

using test::TempDir;
using test::write_file;

void expect_refused(const std::filesystem::path& file, const std::string& fragment) {
  Result<StimulusSpec> r = load_stimulus(file);
  ASSERT_FALSE(r.ok()) << file;
  EXPECT_EQ(r.error().exit_code(), 2);
  EXPECT_NE(r.error().message.find(fragment), std::string::npos) << r.error().message;
}

TEST(StimulusFile, ReadsEveryKey) {
  TempDir dir;
  write_file(dir / "s.toml", R"(
[stimulus]
name = "jade"
mesh = "bunny.glb"
texture = "tex/texture1.png"
flip_inward = false
[material]
mode = "opaque"
rho_d = 0.25
rho_s = 0.5
alpha = 0.01
absorption = 0.1
incident = 2
ambient = 0.2
base_color = [0.1, 0.2, 0.3]
[lighting]
preset = "directional"
direction = [0, 0, 1]
environment = "/maps/room.hdr"
[camera]
azimuth_deg = -30
elevation_deg = 45
fov_deg = 20
margin = 1.5
[image]
width = 320
height = 200
exposure = -1.5
background = [0.5, 0.5, 0.5]
samples = 4
)");
  Result<StimulusSpec> r = load_stimulus(dir / "s.toml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const StimulusSpec& s = *r;
  EXPECT_EQ(s.name, "jade");
  EXPECT_EQ(*s.mesh, dir / "bunny.glb");  // relative to the file
  EXPECT_EQ(*s.texture, dir / "tex/texture1.png");
  EXPECT_EQ(*s.environment, std::filesystem::path("/maps/room.hdr"));  // absolute stays
  EXPECT_FALSE(s.flip_inward);
  EXPECT_EQ(s.material.mode, ward::Mode::Opaque);
  EXPECT_FLOAT_EQ(s.material.rho_d, 0.25f);
  EXPECT_FLOAT_EQ(s.material.rho_s, 0.5f);
  EXPECT_FLOAT_EQ(s.material.alpha, 0.01f);
  EXPECT_FLOAT_EQ(s.material.absorption, 0.1f);
  EXPECT_FLOAT_EQ(s.material.incident, 2.0f);
  EXPECT_FLOAT_EQ(s.material.ambient, 0.2f);
  EXPECT_EQ(s.material.base_color, glm::vec3(0.1f, 0.2f, 0.3f));
  EXPECT_EQ(s.lighting, LightingPreset::Directional);
  EXPECT_EQ(s.light_direction, glm::vec3(0, 0, 1));
  EXPECT_FLOAT_EQ(s.azimuth_deg, -30);
  EXPECT_FLOAT_EQ(s.elevation_deg, 45);
  EXPECT_FLOAT_EQ(s.fov_deg, 20);
  EXPECT_FLOAT_EQ(s.margin, 1.5f);
  EXPECT_EQ(s.width, 320);
  EXPECT_EQ(s.height, 200);
  EXPECT_FLOAT_EQ(s.exposure, -1.5f);
  EXPECT_EQ(s.background, glm::vec3(0.5f));
  EXPECT_EQ(s.pixel_samples, 4);
  // Written back, read again: the same samples.
  write_file(dir / "again.toml", stimulus_to_toml(s));
  Result<StimulusSpec> again = load_stimulus(dir / "again.toml");
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->pixel_samples, 4);
}

TEST(StimulusFile, EmptyFileGivesTheDefaults) {
  TempDir dir;
  write_file(dir / "plain.toml", "");
  Result<StimulusSpec> r = load_stimulus(dir / "plain.toml");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->name, "plain");
  EXPECT_FALSE(r->mesh.has_value());
  EXPECT_EQ(r->material.mode, ward::Mode::Reversed);
  EXPECT_EQ(r->lighting, LightingPreset::Diffused);
  // 16 samples per pixel unless the file says otherwise, and the scene the renderer gets has them.
  EXPECT_EQ(r->pixel_samples, 16);
  Result<LoadedStimulus> loaded = load_stimulus_files(*r);
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->scene().pixel_samples, 16);
}

TEST(StimulusFile, RefusalsNameLineAndKey) {
  TempDir dir;
  write_file(dir / "typo.toml", "[material]\nrho_d = 0.5\nrhos = 0.2\n");
  expect_refused(dir / "typo.toml", "typo.toml:3: material.rhos: unknown key");
  write_file(dir / "range.toml", "[material]\n\nrho_d = 1.5\n");
  expect_refused(dir / "range.toml", "range.toml:3: material.rho_d: 1.5 is out of range (0 to 1)");
  write_file(dir / "type.toml", "[image]\nwidth = \"wide\"\n");
  expect_refused(dir / "type.toml", "type.toml:2: image.width: expected a whole number");
  write_file(dir / "preset.toml", "[lighting]\npreset = \"sunset\"\n");
  expect_refused(dir / "preset.toml", "preset.toml:2: lighting.preset: 'sunset' is not one of diffused, top, front, back, directional");
  write_file(dir / "zero.toml", "[lighting]\npreset = \"directional\"\ndirection = [0, 0, 0]\n");
  expect_refused(dir / "zero.toml", "zero.toml:3: lighting.direction: must not be zero");
  write_file(dir / "colour.toml", "[material]\nbase_color = [1, 1]\n");
  expect_refused(dir / "colour.toml", "colour.toml:2: material.base_color: expected an array of 3 numbers");
  write_file(dir / "syntax.toml", "[material\nrho_d = 1\n");
  expect_refused(dir / "syntax.toml", "syntax.toml:1:");
  write_file(dir / "samples.toml", "[image]\nwidth = 64\nsamples = 12\n");
  expect_refused(dir / "samples.toml", "samples.toml:3: image.samples: pixel samples 12 is not a square number from 1 to 256");
  write_file(dir / "many.toml", "[image]\nsamples = 1024\n");
  expect_refused(dir / "many.toml", "many.toml:2: image.samples: 1024 is out of range (1 to 256)");
  write_file(dir / "table.toml", "[shader]\nx = 1\n");
  expect_refused(dir / "table.toml", "table.toml:1: shader: unknown key");
  expect_refused(dir / "absent.toml", "absent.toml");
}

TEST(StimulusFile, TextureNeedsUvs) {
  TempDir dir;
  write_file(dir / "t.toml", "[stimulus]\ntexture = \"t.png\"\n");
  Result<StimulusSpec> spec = load_stimulus(dir / "t.toml");
  ASSERT_TRUE(spec.ok());
  Result<LoadedStimulus> loaded = load_stimulus_files(*spec);  // the default scene has no UVs
  ASSERT_FALSE(loaded.ok());
  EXPECT_NE(loaded.error().message.find("has no UVs"), std::string::npos) << loaded.error().message;
}

TEST(StimulusFile, ShippedExamplesLoad) {
  const std::filesystem::path examples = std::filesystem::path(LUCENT_SOURCE_DIR) / "stimuli/examples";
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(examples)) {
    if (e.path().extension() != ".toml") continue;
    Result<StimulusSpec> r = load_stimulus(e.path());
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    ++n;
  }
  EXPECT_GE(n, 3);
}

}  // namespace
}  // namespace lucent
