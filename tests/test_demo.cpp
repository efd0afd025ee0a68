// `lucent demo` end to end: every stage on the built-in default scene through the binary, and
// every output it promises (the integration tier: the whole chain, tens of seconds).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "io/image_io.h"
#include "test_support.h"

namespace lucent {
namespace {

TEST(Cli, DemoWritesEveryOutput) {
  test::TempDir dir;
  test::ProcessRun r = test::run_lucent("demo --out '" + dir.path().string() + "' --width 160 --height 120 --protocol '" +
                    std::string(LUCENT_SOURCE_DIR) + "/protocols/printed-texture-study.toml' --set '" +
                    std::string(LUCENT_SOURCE_DIR) + "/stimuli/default.toml'");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"info.json", "info.txt", "stimuli.png", "stimulus_back_reversed.png", "stimulus_back_opaque.png",
                        "stimulus_diffused_reversed.png", "stimulus_diffused_opaque.png", "reference_diffused.png",
                        "reference_back.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  Result<Image> sheet = read_image(dir / "stimuli.png");
  ASSERT_TRUE(sheet.ok());
  EXPECT_EQ(sheet->width, 480);  // opaque, reversed, path-traced
  EXPECT_EQ(sheet->height, 240);
  const auto j = nlohmann::json::parse(test::read_file(dir / "info.json"));
  EXPECT_EQ(j["watertight"], true);
  EXPECT_EQ(j["genus"], 0);
  EXPECT_TRUE(test::output_has(r, "[5/7] stimuli"));
  EXPECT_TRUE(test::output_has(r, "[7/7] set       4 stages built")) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "set/overview.png"));
  for (const char* f : {"bake/ao.png", "textures/contact_sheet.png", "textures/texture1.png", "textures/texture2.png",
                        "textures/scores.csv", "export/default_scene_texture1/default_scene_texture1.3mf",
                        "export/default_scene_texture2/default_scene_texture2.obj",
                        "export/default_scene_texture2/preflight.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  EXPECT_TRUE(test::output_has(r, "(960 responses)")) << r.output;  // 8 simulated observers x 120 trials
}

}  // namespace
}  // namespace lucent
